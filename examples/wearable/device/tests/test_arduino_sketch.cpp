// The Arduino sketch itself, compiled on the host against a fake Arduino core and driven by
// the C++ encoder: motors switch on for a frame's duration, diagonals use two lateral motors,
// and corrupt or stale frames leave the motors alone.
#include "fake_arduino.h"

#include "wroma_haptics.ino"

#include <wroma/haptic_protocol.h>

#include <gtest/gtest.h>

namespace {

// Pin order of the sketch: up 3, down 5, left 6, right 9, forward 10, backward 11.
uint8_t runningMotors() {
  const std::pair<uint8_t, uint8_t> pins[] = {{3, wroma::motor::kUp},       {5, wroma::motor::kDown},
                                              {6, wroma::motor::kLeft},     {9, wroma::motor::kRight},
                                              {10, wroma::motor::kForward}, {11, wroma::motor::kBackward}};
  uint8_t m = 0;
  for (const auto& [pin, bit] : pins) m |= fake_arduino::pin_level[pin] > 0 ? bit : 0;
  return m;
}

void sendAt(const wroma::HapticFrameBytes& f, uint32_t t_ms) {
  fake_arduino::now_ms = t_ms;
  Serial.rx.insert(Serial.rx.end(), f.begin(), f.end());
  loop();
}

void runUntil(uint32_t t_ms) {
  fake_arduino::now_ms = t_ms;
  loop();
}

TEST(ArduinoSketch, HoldsEachPatternForOneSecondAndIgnoresBadFrames) {
  fake_arduino::now_ms = 0;
  setup();
  EXPECT_EQ(Serial.baud, 115200);
  for (uint8_t pin : {3, 5, 6, 9, 10, 11}) EXPECT_EQ(fake_arduino::pin_mode[pin], OUTPUT);
  EXPECT_EQ(runningMotors(), 0);

  wroma::HapticEncoder enc(10);
  sendAt(enc.encode({wroma::motor::kDown | wroma::motor::kLeft, 1000}), 100);  // diagonal
  EXPECT_EQ(runningMotors(), wroma::motor::kDown | wroma::motor::kLeft);
  runUntil(1099);
  EXPECT_EQ(runningMotors(), wroma::motor::kDown | wroma::motor::kLeft);
  runUntil(1100);
  EXPECT_EQ(runningMotors(), 0);

  auto corrupt = enc.encode({wroma::motor::kBackward, 1000});
  corrupt[4] ^= 0x10;
  sendAt(corrupt, 2000);
  EXPECT_EQ(runningMotors(), 0);

  const auto fresh = enc.encode({wroma::motor::kForward, 1000});
  sendAt(fresh, 3000);
  EXPECT_EQ(runningMotors(), wroma::motor::kForward);
  runUntil(4000);
  EXPECT_EQ(runningMotors(), 0);
  sendAt(fresh, 4500);  // replayed: same sequence number
  EXPECT_EQ(runningMotors(), 0);

  sendAt(enc.encode({0, 0}), 5000);  // stop frame while idle keeps everything off
  EXPECT_EQ(runningMotors(), 0);
}

}  // namespace
