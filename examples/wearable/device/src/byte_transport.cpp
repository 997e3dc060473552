#include <wroma/byte_transport.h>

#include <rgbdvio/error.h>

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace wroma {

namespace {

std::string errnoText() {
  return std::strerror(errno);
}

speed_t baudToSpeed(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 921600:
      return B921600;
    default:
      throw rgbdvio::ConfigError("SerialPort: baud " + std::to_string(baud) +
                                 " unsupported; use 9600, 19200, 38400, 57600, 115200, 230400, 460800 or 921600");
  }
}

/// Raw 8N1, no flow control, no echo, no line discipline.
void configureRaw(int fd, speed_t speed, const std::string& path) {
  termios tio{};
  if (tcgetattr(fd, &tio) != 0) throw rgbdvio::DataError("SerialPort: tcgetattr on " + path + ": " + errnoText());
  cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~(CSTOPB | PARENB | CRTSCTS);
  tio.c_iflag &= ~(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (cfsetispeed(&tio, speed) != 0 || cfsetospeed(&tio, speed) != 0 || tcsetattr(fd, TCSANOW, &tio) != 0) {
    throw rgbdvio::DataError("SerialPort: configuring " + path + ": " + errnoText());
  }
}

int openPtyMaster() {
  const int fd = posix_openpt(O_RDWR | O_NOCTTY);
  if (fd < 0) throw rgbdvio::DataError("PseudoTerminal: posix_openpt: " + errnoText());
  if (grantpt(fd) != 0 || unlockpt(fd) != 0) {
    const std::string why = errnoText();
    ::close(fd);
    throw rgbdvio::DataError("PseudoTerminal: grantpt/unlockpt: " + why);
  }
  return fd;
}

}  // namespace

FdTransport::~FdTransport() {
  if (fd_ >= 0) ::close(fd_);
}

void FdTransport::write(const uint8_t* data, size_t len) {
  size_t done = 0;
  while (done < len) {
    const ssize_t n = ::write(fd_, data + done, len - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN) {
        pollfd p{fd_, POLLOUT, 0};
        ::poll(&p, 1, 100);
        continue;
      }
      throw rgbdvio::DataError("write to " + name_ + ": " + errnoText());
    }
    done += static_cast<size_t>(n);
  }
}

size_t FdTransport::read(uint8_t* data, size_t max_len, int timeout_ms) {
  pollfd p{fd_, POLLIN, 0};
  int r;
  do {
    r = ::poll(&p, 1, timeout_ms);
  } while (r < 0 && errno == EINTR);
  if (r < 0) throw rgbdvio::DataError("poll on " + name_ + ": " + errnoText());
  if (r == 0 || !(p.revents & POLLIN)) return 0;
  const ssize_t n = ::read(fd_, data, max_len);
  if (n < 0) {
    if (errno == EAGAIN || errno == EINTR) return 0;
    throw rgbdvio::DataError("read from " + name_ + ": " + errnoText());
  }
  return static_cast<size_t>(n);
}

SerialPort::SerialPort(const std::string& path, int baud) : FdTransport(openSerial(path, baud), path) {}

int SerialPort::openSerial(const std::string& path, int baud) {
  const speed_t speed = baudToSpeed(baud);  // throws before anything is opened
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (fd < 0) throw rgbdvio::DataError("SerialPort: cannot open " + path + ": " + errnoText());
  try {
    configureRaw(fd, speed, path);
  } catch (...) {
    ::close(fd);
    throw;
  }
  return fd;
}

PseudoTerminal::PseudoTerminal() : PseudoTerminal(openPtyMaster()) {}

PseudoTerminal::PseudoTerminal(int master_fd) : FdTransport(master_fd, "pty master") {
  char buf[128];
  if (ptsname_r(master_fd, buf, sizeof(buf)) != 0) {
    throw rgbdvio::DataError("PseudoTerminal: ptsname_r: " + errnoText());
  }
  slave_path_ = buf;
  // The master must not translate bytes either (the line discipline lives on the slave, which
  // SerialPort puts in raw mode).
  const int flags = fcntl(master_fd, F_GETFL);
  if (flags >= 0) fcntl(master_fd, F_SETFL, flags | O_NONBLOCK);
}

size_t InProcessLoopback::read(uint8_t* data, size_t max_len, int /*timeout_ms*/) {
  size_t n = 0;
  while (n < max_len && !bytes_.empty()) {
    data[n++] = bytes_.front();
    bytes_.pop_front();
  }
  return n;
}

}  // namespace wroma
