// Byte transports: frames through a pseudo-terminal (the real termios code path a Bluetooth
// /dev/rfcommN link uses) and through the in-process loopback, decoded on the far side.
#include <wroma/byte_transport.h>
#include <wroma/haptic_link.h>
#include <wroma/haptic_protocol.h>

#include <rgbdvio/error.h>

#include <gtest/gtest.h>

#include <vector>

namespace wroma {
namespace {

std::vector<DecodedHapticFrame> drain(ByteTransport& t, HapticDecoder& dec, size_t expect_bytes) {
  std::vector<DecodedHapticFrame> frames;
  size_t got = 0;
  uint8_t buf[64];
  for (int tries = 0; tries < 100 && got < expect_bytes; ++tries) {
    const size_t n = t.read(buf, sizeof(buf), 100);
    for (size_t i = 0; i < n; ++i) {
      if (auto f = dec.push(buf[i], 0)) frames.push_back(*f);
    }
    got += n;
  }
  return frames;
}

TEST(Transport, PseudoTerminalCarriesFramesThroughTheSerialPortCode) {
  PseudoTerminal pty;
  ASSERT_FALSE(pty.slavePath().empty());
  SerialPort phone(pty.slavePath(), 115200);
  HapticLink link(phone);
  link.send({motor::kUp | motor::kLeft, 1000});
  link.send({motor::kForward, 1000});
  link.send({0, 0});
  HapticDecoder dec;
  const auto frames = drain(pty, dec, 3 * kHapticFrameSize);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].motors, motor::kUp | motor::kLeft);
  EXPECT_EQ(frames[1].motors, motor::kForward);
  EXPECT_EQ(frames[2].duration_ms, 0);
  // Raw mode: 0x0A, 0x0D, 0x11/0x13 (XON/XOFF) and 0x7F pass untouched both ways.
  const uint8_t raw[] = {0x0A, 0x0D, 0x11, 0x13, 0x7F, 0x03, 0x04};
  pty.write(raw, sizeof(raw));
  uint8_t back[16];
  size_t n = 0;
  for (int tries = 0; tries < 20 && n < sizeof(raw); ++tries) n += phone.read(back + n, sizeof(back) - n, 100);
  ASSERT_EQ(n, sizeof(raw));
  for (size_t i = 0; i < n; ++i) EXPECT_EQ(back[i], raw[i]) << i;
}

TEST(Transport, SerialPortReportsBadBaudAndMissingDevice) {
  EXPECT_THROW(SerialPort("/dev/null", 12345), rgbdvio::ConfigError);
  EXPECT_THROW(SerialPort("/dev/wroma-no-such-port", 115200), rgbdvio::DataError);
}

TEST(Transport, InProcessLoopbackToVirtualDeviceHoldsEachPatternForItsDuration) {
  InProcessLoopback wire;
  HapticLink link(wire);
  VirtualHapticDevice device(wire);
  link.send({motor::kDown | motor::kRight, 1000});
  device.poll(5000);
  EXPECT_EQ(device.motorsAt(5000), motor::kDown | motor::kRight);
  EXPECT_EQ(device.motorsAt(5999), motor::kDown | motor::kRight);
  EXPECT_EQ(device.motorsAt(6000), 0);
  // A corrupted frame changes nothing: the next pattern is still the last valid one.
  auto bad = HapticEncoder(200).encode({motor::kBackward, 1000});
  bad[3] ^= 0x01;
  wire.write(bad.data(), bad.size());
  device.poll(5500);
  EXPECT_EQ(device.motorsAt(5500), motor::kDown | motor::kRight);
  EXPECT_EQ(device.framesAccepted(), 1);
  link.send({motor::kBackward, 1000});
  device.poll(7000);
  EXPECT_EQ(device.motorsAt(7500), motor::kBackward);
  EXPECT_EQ(device.framesAccepted(), 2);
}

}  // namespace
}  // namespace wroma
