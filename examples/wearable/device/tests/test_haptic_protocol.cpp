// The haptic frame protocol: C++ encoder against the receiver's C decoder (the one compiled
// into the Arduino sketch), every corruption rejected, resynchronisation, sequence wrap-around.
#include <wroma/haptic_protocol.h>

#include <rgbdvio/error.h>

#include "wroma_haptic_decoder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace wroma {
namespace {

/// Feeds bytes to the C decoder; returns the frames it accepted and every result code.
struct CRun {
  std::vector<wroma_haptic_frame> frames;
  std::vector<wroma_decode_result> results;
};

CRun feedC(wroma_decoder* dec, const std::vector<uint8_t>& bytes, uint32_t t0_ms = 0, uint32_t step_ms = 0) {
  CRun run;
  uint32_t t = t0_ms;
  for (uint8_t b : bytes) {
    wroma_haptic_frame f{};
    const wroma_decode_result r = wroma_decoder_push(dec, b, t, &f);
    run.results.push_back(r);
    if (r == WROMA_DECODE_FRAME) run.frames.push_back(f);
    t += step_ms;
  }
  return run;
}

bool contains(const std::vector<wroma_decode_result>& v, wroma_decode_result r) {
  for (auto x : v)
    if (x == r) return true;
  return false;
}

std::vector<uint8_t> bytesOf(const HapticFrameBytes& f) {
  return std::vector<uint8_t>(f.begin(), f.end());
}

TEST(HapticProtocol, Crc8MatchesTheCheckValueOfCrc8Smbus) {
  // The standard check value of CRC-8 (poly 0x07, init 0, no reflection): "123456789" → 0xF4.
  const uint8_t msg[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(crc8(msg, sizeof(msg)), 0xF4);
  EXPECT_EQ(wroma_crc8(msg, sizeof(msg)), 0xF4);  // the sketch's bitwise implementation
}

TEST(HapticProtocol, EncoderWritesTheDocumentedLayout) {
  HapticEncoder enc(7);
  const HapticFrameBytes f = enc.encode({motor::kUp | motor::kRight, 1000});
  EXPECT_EQ(f[0], 0xA5);
  EXPECT_EQ(f[1], 0x01);
  EXPECT_EQ(f[2], 0x01);  // session start on the first frame
  EXPECT_EQ(f[3], 0x09);
  EXPECT_EQ(f[4], 0xE8);  // 1000 = 0x03E8, little endian
  EXPECT_EQ(f[5], 0x03);
  EXPECT_EQ(f[6], 7);
  EXPECT_EQ(f[7], crc8(f.data() + 1, 6));
  const HapticFrameBytes g = enc.encode({motor::kForward, 1000});
  EXPECT_EQ(g[2], 0x00);
  EXPECT_EQ(g[6], 8);
}

TEST(HapticProtocol, LateralDirectionIsTheUnitRightUpVectorOfTheMask) {
  EXPECT_EQ(lateralDirection(0), Eigen::Vector2d::Zero());
  EXPECT_EQ(lateralDirection(motor::kForward), Eigen::Vector2d::Zero());
  EXPECT_EQ(lateralDirection(motor::kBackward), Eigen::Vector2d::Zero());
  EXPECT_EQ(lateralDirection(motor::kRight), Eigen::Vector2d(1.0, 0.0));
  EXPECT_EQ(lateralDirection(motor::kLeft), Eigen::Vector2d(-1.0, 0.0));
  EXPECT_EQ(lateralDirection(motor::kUp), Eigen::Vector2d(0.0, 1.0));
  EXPECT_EQ(lateralDirection(motor::kDown | motor::kForward), Eigen::Vector2d(0.0, -1.0));
  const double h = std::sqrt(0.5);
  EXPECT_TRUE(lateralDirection(motor::kDown | motor::kLeft).isApprox(Eigen::Vector2d(-h, -h)));
  EXPECT_TRUE(lateralDirection(motor::kUp | motor::kRight).isApprox(Eigen::Vector2d(h, h)));
  // Opposite motors (an invalid mask) cancel.
  EXPECT_EQ(lateralDirection(motor::kLeft | motor::kRight), Eigen::Vector2d::Zero());
  EXPECT_TRUE(lateralDirection(motor::kAll).isZero());
}

TEST(HapticProtocol, EncoderRefusesInvalidMasks) {
  HapticEncoder enc;
  EXPECT_THROW(enc.encode({motor::kUp | motor::kDown, 1000}), rgbdvio::InputError);
  EXPECT_THROW(enc.encode({motor::kLeft | motor::kRight, 1000}), rgbdvio::InputError);
  EXPECT_THROW(enc.encode({motor::kForward | motor::kBackward, 1000}), rgbdvio::InputError);
  EXPECT_THROW(enc.encode({0x40, 1000}), rgbdvio::InputError);
  EXPECT_NO_THROW(enc.encode({motor::kDown | motor::kLeft, 1000}));
  EXPECT_EQ(motorMaskToString(motor::kDown | motor::kLeft), "down+left");
}

TEST(HapticProtocol, RoundTripThroughTheArduinoDecoderForEveryValidMaskAndWrap) {
  HapticEncoder enc(250);  // crosses the 255 → 0 wrap
  wroma_decoder dec;
  wroma_decoder_init(&dec, 50);
  std::vector<HapticCommand> sent;
  std::vector<uint8_t> stream;
  for (int round = 0; round < 3; ++round) {
    for (int m = 0; m < 64; ++m) {
      if (!isValidMotorMask(static_cast<uint8_t>(m))) continue;
      const HapticCommand c{static_cast<uint8_t>(m), static_cast<uint16_t>(m * 997 + round)};
      sent.push_back(c);
      const auto f = enc.encode(c);
      stream.insert(stream.end(), f.begin(), f.end());
    }
  }
  const CRun run = feedC(&dec, stream);
  ASSERT_EQ(run.frames.size(), sent.size());
  for (size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(run.frames[i].motors, sent[i].motors) << i;
    EXPECT_EQ(run.frames[i].duration_ms, sent[i].duration_ms) << i;
    EXPECT_EQ(run.frames[i].sequence, static_cast<uint8_t>(250 + i)) << i;
  }
  EXPECT_EQ(dec.frames_rejected, 0);
}

TEST(HapticProtocol, EverySingleBitFlipIsRejected) {
  // CRC-8 with polynomial 0x07 detects every single-bit error; flips in the start byte make
  // the frame invisible. Either way nothing may be acted on.
  HapticEncoder enc(3);
  const auto frame = bytesOf(enc.encode({motor::kLeft, 1000}));
  for (size_t byte = 0; byte < frame.size(); ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<uint8_t> bad = frame;
      bad[byte] ^= static_cast<uint8_t>(1u << bit);
      wroma_decoder dec;
      wroma_decoder_init(&dec, 0);
      const CRun run = feedC(&dec, bad);
      EXPECT_TRUE(run.frames.empty()) << "byte " << byte << " bit " << bit;
    }
  }
}

TEST(HapticProtocol, WrongVersionAndReservedBitsWithValidCrcAreRejected) {
  HapticEncoder enc;
  auto f = bytesOf(enc.encode({motor::kUp, 1000}));
  const auto recrc = [](std::vector<uint8_t> v) {
    v[7] = crc8(v.data() + 1, 6);
    return v;
  };
  std::vector<uint8_t> v2 = f;
  v2[1] = 0x02;
  std::vector<uint8_t> flags = f;
  flags[2] = 0x81;
  std::vector<uint8_t> reserved = f;
  reserved[3] = 0x41;
  std::vector<uint8_t> opposite = f;
  opposite[3] = motor::kUp | motor::kDown;
  const std::pair<std::vector<uint8_t>, wroma_decode_result> cases[] = {{recrc(v2), WROMA_DECODE_BAD_VERSION},
                                                                        {recrc(flags), WROMA_DECODE_BAD_FIELD},
                                                                        {recrc(reserved), WROMA_DECODE_BAD_FIELD},
                                                                        {recrc(opposite), WROMA_DECODE_BAD_FIELD}};
  for (const auto& [bytes, expected] : cases) {
    wroma_decoder dec;
    wroma_decoder_init(&dec, 0);
    const CRun run = feedC(&dec, bytes);
    EXPECT_TRUE(run.frames.empty());
    EXPECT_EQ(run.results.back(), expected);
  }
}

TEST(HapticProtocol, StaleAndRepeatedSequenceNumbersAreRejectedAcrossTheWrap) {
  HapticEncoder enc(254);
  const auto a = bytesOf(enc.encode({motor::kUp, 1000}));    // 254, session start
  const auto b = bytesOf(enc.encode({motor::kDown, 1000}));  // 255
  const auto c = bytesOf(enc.encode({motor::kLeft, 1000}));  // 0 (wrapped: newer than 255)
  wroma_decoder dec;
  wroma_decoder_init(&dec, 0);
  std::vector<uint8_t> stream;
  for (const auto* f : {&a, &a, &b, &c, &b, &c}) stream.insert(stream.end(), f->begin(), f->end());
  const CRun run = feedC(&dec, stream);
  ASSERT_EQ(run.frames.size(), 3u);  // a, b, c; the repeated a and the replayed b, c are stale
  EXPECT_EQ(run.frames[0].sequence, 254);
  EXPECT_EQ(run.frames[2].sequence, 0);
  EXPECT_EQ(dec.frames_rejected, 3);
  EXPECT_EQ(run.results[8 * 2 - 1], WROMA_DECODE_STALE);  // a session-start frame repeated
  EXPECT_EQ(run.results[8 * 5 - 1], WROMA_DECODE_STALE);  // 255 after 0
  EXPECT_EQ(run.results[8 * 6 - 1], WROMA_DECODE_STALE);  // 0 again
  EXPECT_TRUE(wroma_sequence_is_newer(0, 255));
  EXPECT_TRUE(wroma_sequence_is_newer(126, 255));
  EXPECT_FALSE(wroma_sequence_is_newer(127, 255));  // 128 ahead counts as behind
  EXPECT_FALSE(wroma_sequence_is_newer(200, 200));
}

TEST(HapticProtocol, SessionStartFlagLetsARestartedPhoneBeHeard) {
  HapticEncoder first(100);
  wroma_decoder dec;
  wroma_decoder_init(&dec, 0);
  std::vector<uint8_t> stream = bytesOf(first.encode({motor::kUp, 1000}));
  const auto more = bytesOf(first.encode({motor::kUp, 1000}));
  stream.insert(stream.end(), more.begin(), more.end());
  HapticEncoder restarted(0);  // 0 is "older" than 101, but it starts a session
  const auto r0 = bytesOf(restarted.encode({motor::kRight, 1000}));
  const auto r1 = bytesOf(restarted.encode({motor::kRight, 1000}));
  stream.insert(stream.end(), r0.begin(), r0.end());
  stream.insert(stream.end(), r1.begin(), r1.end());
  const CRun run = feedC(&dec, stream);
  ASSERT_EQ(run.frames.size(), 4u);
  EXPECT_EQ(run.frames[3].sequence, 1);
}

TEST(HapticProtocol, ResynchronisesAfterGarbageAndATruncatedFrame) {
  HapticEncoder enc;
  const auto f1 = bytesOf(enc.encode({motor::kUp, 1000}));
  const auto f2 = bytesOf(enc.encode({motor::kDown | motor::kRight, 1000}));
  const auto f3 = bytesOf(enc.encode({motor::kForward, 1000}));
  std::vector<uint8_t> stream = {0x00, 0xA5, 0xA5, 0x13, 0xFF, 0xA5};  // garbage with fake start bytes
  stream.insert(stream.end(), f1.begin(), f1.end());
  stream.insert(stream.end(), f2.begin(), f2.begin() + 5);  // f2 cut after 5 bytes
  stream.insert(stream.end(), f3.begin(), f3.end());
  wroma_decoder dec;
  wroma_decoder_init(&dec, 0);  // no timeout: recovery must come from the framing itself
  const CRun run = feedC(&dec, stream);
  ASSERT_EQ(run.frames.size(), 2u);
  EXPECT_EQ(run.frames[0].motors, motor::kUp);
  EXPECT_EQ(run.frames[1].motors, motor::kForward);
  EXPECT_TRUE(contains(run.results, WROMA_DECODE_BAD_CRC));
}

TEST(HapticProtocol, InterByteTimeoutDropsAPartialFrame) {
  HapticEncoder enc;
  const auto f = bytesOf(enc.encode({motor::kLeft, 1000}));
  wroma_decoder dec;
  wroma_decoder_init(&dec, 50);
  wroma_haptic_frame out{};
  for (int i = 0; i < 4; ++i) wroma_decoder_push(&dec, f[i], 1000, &out);
  // The rest arrives 200 ms later: the first half is dropped, so the tail cannot form a frame.
  int frames = 0;
  wroma_decode_result first = WROMA_DECODE_NEED_MORE;
  for (int i = 4; i < 8; ++i) {
    const auto r = wroma_decoder_push(&dec, f[i], 1200, &out);
    if (i == 4) first = r;
    frames += r == WROMA_DECODE_FRAME;
  }
  EXPECT_EQ(first, WROMA_DECODE_TRUNCATED);
  EXPECT_EQ(frames, 0);
  // A whole frame after that is accepted, also across the 32-bit millisecond wrap.
  const auto g = bytesOf(enc.encode({motor::kLeft, 1000}));
  const CRun run = feedC(&dec, g, 0xFFFFFFFCu, 1);
  EXPECT_EQ(run.frames.size(), 1u);
}

TEST(HapticProtocol, RandomCorruptionIsNeverActedOn) {
  // Every frame that comes out of a corrupted stream must be one the encoder sent, in order.
  std::mt19937 rng(42);
  HapticEncoder enc;
  std::vector<HapticFrameBytes> sent;
  std::vector<uint8_t> stream;
  for (int i = 0; i < 600; ++i) {
    const uint8_t masks[] = {motor::kUp, motor::kRight | motor::kUp, motor::kForward, motor::kBackward, 0};
    sent.push_back(enc.encode({masks[i % 5], 1000}));
    std::vector<uint8_t> f(sent.back().begin(), sent.back().end());
    switch (rng() % 6) {
      case 0:
        f[1 + rng() % 7] ^= static_cast<uint8_t>(1u << (rng() % 8));
        break;  // bit flip
      case 1:
        f.resize(1 + rng() % 7);
        break;  // truncation
      case 2:
        f.insert(f.begin(), static_cast<uint8_t>(rng()));
        break;  // leading garbage
      default:
        break;
    }
    stream.insert(stream.end(), f.begin(), f.end());
  }
  wroma_decoder dec;
  wroma_decoder_init(&dec, 0);
  const CRun run = feedC(&dec, stream);
  HapticDecoder cpp(0);
  size_t cpp_frames = 0;
  for (uint8_t b : stream) cpp_frames += cpp.push(b, 0).has_value();
  EXPECT_EQ(cpp_frames, run.frames.size());
  EXPECT_GT(run.frames.size(), 250u);  // half the frames are intact; most of them get through
  // Find each accepted frame among the sent ones with the same content and sequence.
  size_t from = 0;
  for (const auto& f : run.frames) {
    bool found = false;
    for (; from < sent.size(); ++from) {
      const auto& s = sent[from];
      if (s[6] == f.sequence && s[3] == f.motors && (s[4] | (s[5] << 8)) == f.duration_ms) {
        found = true;
        ++from;
        break;
      }
    }
    ASSERT_TRUE(found) << "decoded a frame that was never sent: seq " << int(f.sequence);
  }
}

}  // namespace
}  // namespace wroma
