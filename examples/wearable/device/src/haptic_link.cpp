#include <wroma/haptic_link.h>

namespace wroma {

HapticFrameBytes HapticLink::send(const HapticCommand& command) {
  const HapticFrameBytes bytes = encoder_.encode(command);
  transport_.write(bytes.data(), bytes.size());
  ++frames_sent_;
  return bytes;
}

void VirtualHapticDevice::poll(uint32_t now_ms) {
  uint8_t buf[64];
  size_t n;
  while ((n = transport_.read(buf, sizeof(buf), 0)) > 0) {
    for (size_t i = 0; i < n; ++i) {
      if (const auto f = decoder_.push(buf[i], now_ms)) {
        motors_ = f->motors;
        start_ms_ = now_ms;
        duration_ms_ = f->duration_ms;
      }
    }
  }
}

uint8_t VirtualHapticDevice::motorsAt(uint32_t now_ms) const {
  return static_cast<uint32_t>(now_ms - start_ms_) < duration_ms_ ? motors_ : 0;
}

}  // namespace wroma
