#include <wroma/haptic_protocol.h>

#include <rgbdvio/error.h>

#include "wroma_haptic_decoder.h"

#include <utility>

namespace wroma {

static_assert(kHapticStartByte == WROMA_HAPTIC_START_BYTE, "C and C++ start bytes differ");
static_assert(kHapticVersion == WROMA_HAPTIC_VERSION, "C and C++ versions differ");
static_assert(kHapticFrameSize == WROMA_HAPTIC_FRAME_SIZE, "C and C++ frame sizes differ");
static_assert(motor::kAll == WROMA_MOTOR_ALL && motor::kBackward == WROMA_MOTOR_BACKWARD &&
                  motor::kForward == WROMA_MOTOR_FORWARD && motor::kUp == WROMA_MOTOR_UP,
              "C and C++ motor bits differ");

namespace {

struct Crc8Table {
  std::array<uint8_t, 256> t{};
  constexpr Crc8Table() {
    for (int i = 0; i < 256; ++i) {
      uint8_t c = static_cast<uint8_t>(i);
      for (int b = 0; b < 8; ++b) c = static_cast<uint8_t>((c & 0x80) ? (c << 1) ^ 0x07 : (c << 1));
      t[i] = c;
    }
  }
};
constexpr Crc8Table kCrcTable;

}  // namespace

uint8_t crc8(const uint8_t* data, size_t len) {
  uint8_t crc = 0;
  for (size_t i = 0; i < len; ++i) crc = kCrcTable.t[crc ^ data[i]];
  return crc;
}

Eigen::Vector2d lateralDirection(uint8_t motors) {
  Eigen::Vector2d v = Eigen::Vector2d::Zero();
  if (motors & motor::kRight) v.x() += 1.0;
  if (motors & motor::kLeft) v.x() -= 1.0;
  if (motors & motor::kUp) v.y() += 1.0;
  if (motors & motor::kDown) v.y() -= 1.0;
  return v.norm() > 0.0 ? Eigen::Vector2d(v.normalized()) : v;
}

bool isValidMotorMask(uint8_t m) {
  if ((m & ~motor::kAll) != 0) return false;
  const auto both = [m](uint8_t a, uint8_t b) { return (m & a) && (m & b); };
  return !both(motor::kUp, motor::kDown) && !both(motor::kLeft, motor::kRight) &&
         !both(motor::kForward, motor::kBackward);
}

std::string motorMaskToString(uint8_t m) {
  static const std::pair<uint8_t, const char*> kNames[] = {
      {motor::kUp, "up"},       {motor::kDown, "down"},       {motor::kLeft, "left"},
      {motor::kRight, "right"}, {motor::kForward, "forward"}, {motor::kBackward, "backward"}};
  std::string out;
  for (const auto& [bit, name] : kNames) {
    if (m & bit) out += (out.empty() ? "" : "+") + std::string(name);
  }
  return out.empty() ? "none" : out;
}

HapticFrameBytes HapticEncoder::encode(const HapticCommand& command) {
  if (!isValidMotorMask(command.motors)) {
    throw rgbdvio::InputError("HapticEncoder: motor mask 0x" + std::to_string(command.motors) +
                              " has reserved bits or opposite motors (e.g. up and down) at once");
  }
  HapticFrameBytes f{};
  f[0] = kHapticStartByte;
  f[1] = kHapticVersion;
  f[2] = session_started_ ? 0 : kHapticFlagSessionStart;
  f[3] = command.motors;
  f[4] = static_cast<uint8_t>(command.duration_ms & 0xFF);
  f[5] = static_cast<uint8_t>(command.duration_ms >> 8);
  f[6] = next_sequence_;
  f[7] = crc8(f.data() + 1, kHapticFrameSize - 2);
  session_started_ = true;
  ++next_sequence_;  // uint8_t: wraps at 256 by design
  return f;
}

const char* toString(DecodeEvent e) {
  switch (e) {
    case DecodeEvent::need_more:
      return "need_more";
    case DecodeEvent::frame:
      return "frame";
    case DecodeEvent::garbage:
      return "garbage";
    case DecodeEvent::bad_crc:
      return "bad_crc";
    case DecodeEvent::bad_version:
      return "bad_version";
    case DecodeEvent::bad_field:
      return "bad_field";
    case DecodeEvent::stale:
      return "stale";
    case DecodeEvent::truncated:
      return "truncated";
  }
  return "unknown";
}

struct HapticDecoder::State {
  wroma_decoder dec;
};

HapticDecoder::HapticDecoder(uint32_t inter_byte_timeout_ms) : state_(new State) {
  wroma_decoder_init(&state_->dec, inter_byte_timeout_ms);
}

HapticDecoder::~HapticDecoder() {
  delete state_;
}

std::optional<DecodedHapticFrame> HapticDecoder::push(uint8_t byte, uint32_t now_ms) {
  wroma_haptic_frame f{};
  const wroma_decode_result r = wroma_decoder_push(&state_->dec, byte, now_ms, &f);
  switch (r) {
    case WROMA_DECODE_NEED_MORE:
      last_event_ = DecodeEvent::need_more;
      break;
    case WROMA_DECODE_FRAME:
      last_event_ = DecodeEvent::frame;
      break;
    case WROMA_DECODE_GARBAGE:
      last_event_ = DecodeEvent::garbage;
      break;
    case WROMA_DECODE_BAD_CRC:
      last_event_ = DecodeEvent::bad_crc;
      break;
    case WROMA_DECODE_BAD_VERSION:
      last_event_ = DecodeEvent::bad_version;
      break;
    case WROMA_DECODE_BAD_FIELD:
      last_event_ = DecodeEvent::bad_field;
      break;
    case WROMA_DECODE_STALE:
      last_event_ = DecodeEvent::stale;
      break;
    case WROMA_DECODE_TRUNCATED:
      last_event_ = DecodeEvent::truncated;
      break;
  }
  if (r != WROMA_DECODE_FRAME) return std::nullopt;
  return DecodedHapticFrame{f.flags, f.motors, f.duration_ms, f.sequence};
}

int HapticDecoder::framesOk() const {
  return state_->dec.frames_ok;
}
int HapticDecoder::framesRejected() const {
  return state_->dec.frames_rejected;
}
int HapticDecoder::bytesDropped() const {
  return state_->dec.bytes_dropped;
}

}  // namespace wroma
