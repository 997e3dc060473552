// Phone → Bluno Nano haptic frames (paper section III: six motors, a diagonal is two lateral
// motors, each pattern held for one second). The encoder here and the receiver's C decoder in
// arduino/wroma_haptics/ share the byte layout documented in docs/haptic_protocol.md; the
// tests run the C decoder on the host against this encoder so the two stay in step.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace wroma {

namespace motor {
constexpr uint8_t kUp = 0x01;
constexpr uint8_t kDown = 0x02;
constexpr uint8_t kLeft = 0x04;
constexpr uint8_t kRight = 0x08;
constexpr uint8_t kForward = 0x10;
constexpr uint8_t kBackward = 0x20;
constexpr uint8_t kAll = 0x3F;
}  // namespace motor

constexpr uint8_t kHapticStartByte = 0xA5;
constexpr uint8_t kHapticVersion = 0x01;
constexpr size_t kHapticFrameSize = 8;
constexpr uint8_t kHapticFlagSessionStart = 0x01;

using HapticFrameBytes = std::array<uint8_t, kHapticFrameSize>;

/// One vibration pattern: which motors, for how long (0 ms switches every motor off).
struct HapticCommand {
  uint8_t motors = 0;
  uint16_t duration_ms = 1000;
};

/// The unit (right, up) direction of a mask's lateral motors (up, down, left, right; a diagonal
/// is two of them), zero when it has none or they cancel. Forward and backward are ignored.
Eigen::Vector2d lateralDirection(uint8_t motors);

/// "up+right" style names of the motors in a mask, "none" for 0.
std::string motorMaskToString(uint8_t motors);

/// True when the mask has no reserved bit and no pair of opposite motors.
bool isValidMotorMask(uint8_t motors);

/// CRC-8 (polynomial 0x07, init 0x00, MSB first, no final xor), table-driven.
uint8_t crc8(const uint8_t* data, size_t len);

/// Builds frames with an increasing sequence number (wrapping at 256). The first frame of a
/// session carries the session-start flag so a receiver that saw an earlier session accepts it.
class HapticEncoder {
 public:
  explicit HapticEncoder(uint8_t first_sequence = 0) : next_sequence_(first_sequence) {}
  /// Throws rgbdvio::InputError for an invalid motor mask (reserved bits, opposite motors).
  HapticFrameBytes encode(const HapticCommand& command);
  /// The next frame will carry the session-start flag again.
  void restartSession() { session_started_ = false; }
  uint8_t nextSequence() const { return next_sequence_; }

 private:
  uint8_t next_sequence_;
  bool session_started_ = false;
};

/// Why the decoder dropped bytes or a frame (mirrors wroma_decode_result of the C decoder).
enum class DecodeEvent { need_more, frame, garbage, bad_crc, bad_version, bad_field, stale, truncated };
const char* toString(DecodeEvent event);

struct DecodedHapticFrame {
  uint8_t flags = 0;
  uint8_t motors = 0;
  uint16_t duration_ms = 0;
  uint8_t sequence = 0;
};

/// The receiver's streaming decoder (the Arduino sketch's C code) behind a C++ interface, for
/// the phone-side loopbacks and the virtual device. Not thread-safe.
class HapticDecoder {
 public:
  /// A partial frame whose bytes stop for longer than `inter_byte_timeout_ms` is dropped
  /// (0: never).
  explicit HapticDecoder(uint32_t inter_byte_timeout_ms = 50);
  ~HapticDecoder();
  HapticDecoder(const HapticDecoder&) = delete;
  HapticDecoder& operator=(const HapticDecoder&) = delete;

  /// Feeds one byte received at `now_ms`; a frame only when it is valid and fresh.
  std::optional<DecodedHapticFrame> push(uint8_t byte, uint32_t now_ms);
  DecodeEvent lastEvent() const { return last_event_; }
  int framesOk() const;
  int framesRejected() const;
  int bytesDropped() const;

 private:
  struct State;
  State* state_;
  DecodeEvent last_event_ = DecodeEvent::need_more;
};

}  // namespace wroma
