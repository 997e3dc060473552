// The few Arduino calls wroma_haptics.ino makes, backed by plain variables so the sketch's
// setup()/loop() run on the host under test (time, serial bytes and pin levels are ours).
#pragma once

#include <cstdint>
#include <deque>
#include <map>

namespace fake_arduino {
inline uint32_t now_ms = 0;
inline std::map<uint8_t, int> pin_level;  // last analogWrite/digitalWrite value per pin
inline std::map<uint8_t, int> pin_mode;
}  // namespace fake_arduino

constexpr int OUTPUT = 1;
constexpr int LOW = 0;

inline uint32_t millis() {
  return fake_arduino::now_ms;
}
inline void pinMode(uint8_t pin, int mode) {
  fake_arduino::pin_mode[pin] = mode;
}
inline void digitalWrite(uint8_t pin, int v) {
  fake_arduino::pin_level[pin] = v ? 255 : 0;
}
inline void analogWrite(uint8_t pin, int v) {
  fake_arduino::pin_level[pin] = v;
}

struct FakeSerial {
  std::deque<uint8_t> rx;
  long baud = 0;
  void begin(long b) { baud = b; }
  int available() const { return static_cast<int>(rx.size()); }
  int read() {
    if (rx.empty()) return -1;
    const int b = rx.front();
    rx.pop_front();
    return b;
  }
};
inline FakeSerial Serial;
