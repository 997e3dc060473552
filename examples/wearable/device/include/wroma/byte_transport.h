// Byte links between the phone and the haptic unit: a POSIX serial port (USB serial, or a
// Bluetooth SPP link bound to /dev/rfcommN), a pseudo-terminal pair for loopback tests of the
// real serial code path, and an in-process byte queue.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <utility>

namespace wroma {

class ByteTransport {
 public:
  virtual ~ByteTransport() = default;
  /// Writes all `len` bytes (blocking until the kernel took them). Throws rgbdvio::DataError
  /// when the link fails.
  virtual void write(const uint8_t* data, size_t len) = 0;
  /// Reads up to `max_len` bytes, waiting at most `timeout_ms` for the first one (0: poll).
  /// Returns the number read (0 on timeout).
  virtual size_t read(uint8_t* data, size_t max_len, int timeout_ms) = 0;
  virtual std::string name() const = 0;
};

/// A file-descriptor link (serial port or pty side); closes the descriptor when destroyed.
class FdTransport : public ByteTransport {
 public:
  FdTransport(int fd, std::string name) : fd_(fd), name_(std::move(name)) {}
  ~FdTransport() override;
  FdTransport(const FdTransport&) = delete;
  FdTransport& operator=(const FdTransport&) = delete;
  void write(const uint8_t* data, size_t len) override;
  size_t read(uint8_t* data, size_t max_len, int timeout_ms) override;
  std::string name() const override { return name_; }
  int fd() const { return fd_; }

 private:
  int fd_;
  std::string name_;
};

/// Opens `path` (e.g. /dev/ttyUSB0, /dev/rfcomm0, a pty slave) raw, 8N1, no flow control, at
/// `baud` (9600, 19200, 38400, 57600, 115200, 230400, 460800 or 921600; the Bluno Nano's
/// BLE-serial bridge runs at 115200). Throws rgbdvio::ConfigError for another baud and
/// rgbdvio::DataError naming the path when it cannot be opened or configured.
class SerialPort : public FdTransport {
 public:
  explicit SerialPort(const std::string& path, int baud = 115200);

 private:
  static int openSerial(const std::string& path, int baud);
};

/// A pseudo-terminal pair (posix_openpt): the master side is a ByteTransport standing for the
/// haptic unit; open `slavePath()` with SerialPort to exercise the phone's real serial code.
class PseudoTerminal : public FdTransport {
 public:
  PseudoTerminal();
  const std::string& slavePath() const { return slave_path_; }

 private:
  explicit PseudoTerminal(int master_fd);
  std::string slave_path_;
};

/// Bytes written are the bytes read, in order, in this process (tests, the simulated device).
class InProcessLoopback : public ByteTransport {
 public:
  void write(const uint8_t* data, size_t len) override { bytes_.insert(bytes_.end(), data, data + len); }
  size_t read(uint8_t* data, size_t max_len, int timeout_ms) override;
  std::string name() const override { return "in-process loopback"; }
  size_t pending() const { return bytes_.size(); }

 private:
  std::deque<uint8_t> bytes_;
};

}  // namespace wroma
