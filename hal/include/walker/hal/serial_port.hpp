#pragma once
// A serial port through POSIX termios (SPEC §9: no libserialport): raw 8N1, no flow control,
// non-blocking, exclusive (TIOCEXCL) while open and released (TIOCNXCL) before it is closed, at a
// configured baud rate. Works the same on a USB serial adapter, a UART and a pseudo-terminal
// (walkersim).
//
// States (hal/io_result.hpp):
//   kClosed  — before open(); no file descriptor.
//   kOpen    — configured; read()/write() reach the device.
//   kBackoff — the device failed (EOF = hang-up/unplug, EIO, ...) or could not be opened; the
//              descriptor is closed and service(now) reopens it when the back-off is due.
// Non-copyable: it owns the file descriptor.
#include <cstdint>
#include <string>

#include "walker/hal/backoff.hpp"
#include "walker/hal/byte_stream.hpp"

namespace walker::hal {

struct SerialSettings {
  std::string path = "/dev/ttyUSB0";
  int baud = 921600;
  BackoffPolicy backoff;
};

struct SerialStats {
  std::uint64_t opens = 0;          // successful opens (the first, then reopens)
  std::uint64_t open_failures = 0;  // failed attempts
  std::uint64_t disconnects = 0;    // an open device failed (EOF, EIO, ...)
  std::uint64_t bytes_read = 0;
  std::uint64_t bytes_written = 0;
  int last_errno = 0;  // of the last failure
};

class SerialPort final : public ByteStream {
 public:
  explicit SerialPort(SerialSettings settings);
  ~SerialPort() override;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  /// True for the baud rates termios has a constant for (1200 … 4000000).
  static bool supportedBaud(int baud) noexcept;

  /// Opens and configures the port now. Returns "" on success, else a message naming the path
  /// ("/dev/ttyUSB0: No such file or directory"; EACCES adds a hint about the dialout group).
  /// On failure the port is in kBackoff, so service() keeps trying.
  std::string open(std::int64_t now_ns = 0);
  void close() noexcept;

  IoResult read(std::span<std::uint8_t> into) noexcept override;
  IoResult write(std::span<const std::uint8_t> bytes) noexcept override;
  DeviceState state() const noexcept override { return state_; }
  /// In kBackoff, reopens when due (a few syscalls: open, tcsetattr). Allocation-free.
  void service(std::int64_t now_ns) noexcept override;

  const SerialSettings& settings() const noexcept { return settings_; }
  const SerialStats& stats() const noexcept { return stats_; }
  const Backoff& backoff() const noexcept { return backoff_; }
  /// The descriptor (−1 unless kOpen), for poll() in tools and tests.
  int fd() const noexcept { return fd_; }

 private:
  int openAndConfigure() noexcept;  // the fd, or −errno
  int attempt() noexcept;           // open now: 0, or the errno (then in kBackoff)
  void fail(int error) noexcept;
  void closeDescriptor() noexcept;  // TIOCNXCL, close

  SerialSettings settings_;
  int fd_ = -1;
  DeviceState state_ = DeviceState::kClosed;
  Backoff backoff_;
  std::int64_t last_now_ns_ = 0;
  SerialStats stats_;
};

}  // namespace walker::hal
