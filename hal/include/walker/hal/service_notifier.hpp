#pragma once
// Tells systemd how the service is doing, without libsystemd: the notify datagram protocol of
// sd_notify(3). Each message is one datagram of newline-separated assignments ("READY=1",
// "STATUS=TRACK 100 Hz", "WATCHDOG=1") sent to the AF_UNIX SOCK_DGRAM socket named by
// $NOTIFY_SOCKET (a filesystem path "/run/systemd/notify", or an abstract name "@..."). The
// kernel attaches our credentials, which is how NotifyAccess=main recognises the main process.
//
// States:
//   disabled — NOTIFY_SOCKET unset (not started by systemd, or Type=simple) or unusable (then
//              problem() says why); every message returns false and counts nothing.
//   enabled  — a socket is open; each message is one non-blocking sendmsg (MSG_DONTWAIT |
//              MSG_NOSIGNAL). A full socket buffer (systemd busy) or a vanished peer (systemd
//              re-executing) returns false and counts a failure: the caller is never blocked
//              or killed by SIGPIPE, and the next message tries again.
// After construction nothing allocates: messages are built in a fixed buffer, STATUS= text is
// truncated at a UTF-8 character boundary and its control characters become spaces (a newline
// would start a new assignment; systemd ignores a STATUS= that is not valid UTF-8).
// Move-only: it owns the socket's file descriptor.
#include <sys/socket.h>
#include <sys/un.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace walker::hal {

class ServiceNotifier {
 public:
  /// STATUS= text longer than this is truncated (systemd shows one line in `systemctl status`).
  static constexpr std::size_t kMaxStatusBytes = 255;
  /// systemd reads at most this much of one notify datagram (NOTIFY_BUFFER_MAX = PIPE_BUF).
  static constexpr std::size_t kMaxDatagramBytes = 4096;

  /// Reads NOTIFY_SOCKET, WATCHDOG_USEC and WATCHDOG_PID (sd_notify(3), sd_watchdog_enabled(3)).
  /// Never fails: a missing or unusable socket gives a disabled notifier (see problem()).
  static ServiceNotifier fromEnvironment();

  ServiceNotifier() noexcept = default;  // disabled
  ~ServiceNotifier();
  ServiceNotifier(ServiceNotifier&& other) noexcept;
  ServiceNotifier& operator=(ServiceNotifier&& other) noexcept;
  ServiceNotifier(const ServiceNotifier&) = delete;
  ServiceNotifier& operator=(const ServiceNotifier&) = delete;

  /// NOTIFY_SOCKET was set and usable: messages are sent.
  bool enabled() const noexcept { return fd_ >= 0; }
  /// WATCHDOG_USEC·1000 when WATCHDOG_PID is unset or ours, else 0 (no watchdog). Also 0 when
  /// WATCHDOG_USEC is not a positive decimal number. Send watchdog() at least twice as often.
  std::int64_t watchdogIntervalNs() const noexcept { return watchdog_interval_ns_; }

  bool ready(std::string_view status = {}) noexcept;  // "READY=1" [+ "\nSTATUS=..."]
  bool status(std::string_view text) noexcept;        // "STATUS=..."
  bool watchdog() noexcept;                           // "WATCHDOG=1"
  bool reloading() noexcept;                          // "RELOADING=1"
  bool stopping() noexcept;                           // "STOPPING=1"
  /// Any newline-separated assignment list, sent as is (1 to kMaxDatagramBytes bytes).
  bool send(std::string_view raw) noexcept;

  /// Datagrams sent, and messages that could not be sent while enabled.
  std::uint64_t sent() const noexcept { return sent_; }
  std::uint64_t failures() const noexcept { return failures_; }
  /// errno of the last failed send (EAGAIN: socket full; ECONNREFUSED, ENOENT: peer gone;
  /// EMSGSIZE: message too long), 0 before any failure.
  int lastError() const noexcept { return last_error_; }
  /// Why the notifier is disabled although NOTIFY_SOCKET was set, or why there is no watchdog
  /// although WATCHDOG_USEC was set, for the start-up log; empty when there is nothing to say.
  const std::string& problem() const noexcept { return problem_; }
  /// The socket as NOTIFY_SOCKET named it ("" when disabled).
  const std::string& socketName() const noexcept { return socket_name_; }

 private:
  void openSocket(std::string_view name);
  void readWatchdog(const char* usec, const char* pid);
  bool sendWithStatus(std::string_view head, std::string_view status) noexcept;
  void close() noexcept;

  int fd_ = -1;
  sockaddr_un address_{};
  socklen_t address_length_ = 0;
  std::int64_t watchdog_interval_ns_ = 0;
  std::uint64_t sent_ = 0;
  std::uint64_t failures_ = 0;
  int last_error_ = 0;
  std::string problem_;
  std::string socket_name_;
  // The longest message built here: "READY=1\nSTATUS=" (15 bytes) + kMaxStatusBytes.
  std::array<char, 15 + kMaxStatusBytes> buffer_{};
};

}  // namespace walker::hal
