#include "walker/hal/serial_port.hpp"

#include <fcntl.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <utility>

namespace walker::hal {

namespace {

struct BaudEntry {
  int baud;
  speed_t code;
};

constexpr std::array<BaudEntry, 22> kBauds = {{
    {1200, B1200},       {2400, B2400},
    {4800, B4800},       {9600, B9600},
    {19200, B19200},     {38400, B38400},
    {57600, B57600},     {115200, B115200},
    {230400, B230400},   {460800, B460800},
    {500000, B500000},   {576000, B576000},
    {921600, B921600},   {1000000, B1000000},
    {1152000, B1152000}, {1500000, B1500000},
    {2000000, B2000000}, {2500000, B2500000},
    {3000000, B3000000}, {3500000, B3500000},
    {4000000, B4000000}, {0, B0},
}};

speed_t baudCode(int baud) noexcept {
  for (const auto& e : kBauds)
    if (e.baud == baud && baud != 0) return e.code;
  return B0;
}

}  // namespace

SerialPort::SerialPort(SerialSettings settings)
    : settings_(std::move(settings)), backoff_(settings_.backoff) {}

SerialPort::~SerialPort() {
  close();
}

bool SerialPort::supportedBaud(int baud) noexcept {
  return baudCode(baud) != B0;
}

int SerialPort::openAndConfigure() noexcept {
  const speed_t speed = baudCode(settings_.baud);
  if (speed == B0) return -EINVAL;
  const int fd = ::open(settings_.path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return -errno;
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    const int e = errno;  // ENOTTY: a regular file or a device that is not a terminal
    ::close(fd);
    return -e;
  }
  // Raw 8N1: no line editing, no echo, no CR/NL translation, no software or hardware flow
  // control, 8 data bits, no parity, one stop bit, receiver on, modem lines ignored.
  ::cfmakeraw(&tio);
  tio.c_cflag &= ~static_cast<tcflag_t>(PARENB | CSTOPB | CSIZE | CRTSCTS);
  tio.c_cflag |= CS8 | CREAD | CLOCAL;
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  // VMIN 1 / VTIME 0 with O_NONBLOCK: no data reads EAGAIN, and only a hang-up reads 0. (With
  // VMIN 0 the line discipline returns 0 for "no data" too, and a hang-up would look alike.)
  tio.c_cc[VMIN] = 1;
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0 ||
      ::tcsetattr(fd, TCSANOW, &tio) != 0) {
    const int e = errno;
    ::close(fd);
    return -e;
  }
  // Another process reading the same port would steal bytes; refuse to share it.
  ::ioctl(fd, TIOCEXCL);
  ::tcflush(fd, TCIFLUSH);  // bytes from before we opened are stale
  return fd;
}

int SerialPort::attempt() noexcept {
  const int fd = openAndConfigure();
  if (fd < 0) {
    ++stats_.open_failures;
    fail(-fd);
    return -fd;
  }
  fd_ = fd;
  state_ = DeviceState::kOpen;
  backoff_.succeeded();
  ++stats_.opens;
  return 0;
}

std::string SerialPort::open(std::int64_t now_ns) {
  close();
  last_now_ns_ = now_ns;
  if (baudCode(settings_.baud) == B0) {
    fail(EINVAL);
    return settings_.path + ": unsupported baud rate " + std::to_string(settings_.baud);
  }
  const int error = attempt();
  if (error == 0) return {};
  std::string msg = describeErrno(settings_.path, error);
  if (error == EACCES) msg += " (is the user in the device's group, e.g. dialout?)";
  if (error == ENOTTY) msg += " (not a serial device)";
  if (error == EBUSY)
    msg +=
        " (another program opened it exclusively, TIOCEXCL; or one that died left a "
        "pseudo-terminal so, which only its owner can clear)";
  return msg;
}

void SerialPort::close() noexcept {
  closeDescriptor();
  state_ = DeviceState::kClosed;
}

void SerialPort::closeDescriptor() noexcept {
  if (fd_ < 0) return;
  // TIOCEXCL lives on the terminal, not on our descriptor: on a pseudo-terminal whose other side
  // stays open (walkersim) it would outlast this close, and every later open by a user without
  // CAP_SYS_ADMIN — walkerd restarted under its unit — would fail with EBUSY. Give it up first.
  // (A USB adapter's terminal is freed at its last close; there the call changes nothing. After a
  // hang-up it fails, harmlessly.)
  ::ioctl(fd_, TIOCNXCL);
  ::close(fd_);
  fd_ = -1;
}

void SerialPort::fail(int error) noexcept {
  closeDescriptor();
  state_ = DeviceState::kBackoff;
  stats_.last_errno = error;
  backoff_.failed(last_now_ns_);
}

void SerialPort::service(std::int64_t now_ns) noexcept {
  last_now_ns_ = now_ns;
  if (state_ == DeviceState::kBackoff && backoff_.due(now_ns)) attempt();
}

IoResult SerialPort::read(std::span<std::uint8_t> into) noexcept {
  if (state_ != DeviceState::kOpen) return IoResult::closed();
  if (into.empty()) return IoResult::wouldBlock();
  const ssize_t n = ::read(fd_, into.data(), into.size());
  if (n > 0) {
    stats_.bytes_read += static_cast<std::uint64_t>(n);
    return IoResult::done(static_cast<std::size_t>(n));
  }
  if (n < 0 && (errno == EAGAIN || errno == EINTR)) return IoResult::wouldBlock();
  // 0 from a non-blocking terminal is a hang-up (the USB adapter went away, the pty's other
  // side closed); EIO and friends are the same for our purpose: close, back off, reopen.
  const int e = n == 0 ? 0 : errno;
  ++stats_.disconnects;
  fail(e);
  return n == 0 ? IoResult::closed() : IoResult::failed(e);
}

IoResult SerialPort::write(std::span<const std::uint8_t> bytes) noexcept {
  if (state_ != DeviceState::kOpen) return IoResult::closed();
  if (bytes.empty()) return IoResult::done(0);
  const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
  if (n >= 0) {
    stats_.bytes_written += static_cast<std::uint64_t>(n);
    return n == 0 ? IoResult::wouldBlock() : IoResult::done(static_cast<std::size_t>(n));
  }
  if (errno == EAGAIN || errno == EINTR) return IoResult::wouldBlock();
  const int e = errno;
  ++stats_.disconnects;
  fail(e);
  return IoResult::failed(e);
}

}  // namespace walker::hal
