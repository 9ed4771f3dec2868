#include "walker/hal/service_notifier.hpp"

#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <utility>

#include "walker/hal/io_result.hpp"

namespace walker::hal {

namespace {

constexpr std::string_view kReady = "READY=1";
constexpr std::string_view kReadyWithStatus = "READY=1\nSTATUS=";
constexpr std::string_view kStatus = "STATUS=";

/// A positive decimal number of at most `max`, digits only (no sign, no spaces), or 0.
std::uint64_t parsePositive(std::string_view text, std::uint64_t max) noexcept {
  if (text.empty()) return 0;
  std::uint64_t value = 0;
  for (const char c : text) {
    if (c < '0' || c > '9') return 0;
    const auto digit = static_cast<std::uint64_t>(c - '0');
    if (value > (max - digit) / 10) return 0;
    value = value * 10 + digit;
  }
  return value;
}

/// How many bytes of `text` fit in `room` without cutting a UTF-8 character in two.
std::size_t utf8Prefix(std::string_view text, std::size_t room) noexcept {
  if (text.size() <= room) return text.size();
  std::size_t n = room;
  // text[n] is the first byte left out: a continuation byte (10xxxxxx) means the cut falls
  // inside a character, so the character's leading bytes go too.
  while (n > 0 && (static_cast<unsigned char>(text[n]) & 0xC0U) == 0x80U)
    --n;
  return n;
}

}  // namespace

ServiceNotifier ServiceNotifier::fromEnvironment() {
  ServiceNotifier notifier;
  // getenv is not thread-safe against setenv: call this at start-up, before threads exist.
  if (const char* socket = std::getenv("NOTIFY_SOCKET"); socket != nullptr)
    notifier.openSocket(socket);
  notifier.readWatchdog(std::getenv("WATCHDOG_USEC"), std::getenv("WATCHDOG_PID"));
  return notifier;
}

void ServiceNotifier::openSocket(std::string_view name) {
  const std::string quoted = "NOTIFY_SOCKET=\"" + std::string(name) + "\"";
  // sd_notify(3): an absolute path, or '@' for Linux's abstract namespace (leading NUL byte).
  // systemd 252 (Debian 12) knows no other form.
  if (name.empty() || (name.front() != '/' && name.front() != '@')) {
    problem_ = quoted + ": not an absolute path or an @abstract socket name; not notifying";
    return;
  }
  if (name.size() >= sizeof(address_.sun_path)) {
    problem_ = quoted + ": longer than a Unix socket address (" +
               std::to_string(sizeof(address_.sun_path) - 1) + " bytes); not notifying";
    return;
  }
  address_ = {};
  address_.sun_family = AF_UNIX;
  std::memcpy(address_.sun_path, name.data(), name.size());
  // A path counts its terminating NUL; an abstract name is exactly its bytes after the NUL.
  address_length_ = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name.size() +
                                           (name.front() == '/' ? 1 : 0));
  if (name.front() == '@') address_.sun_path[0] = '\0';

  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) {
    problem_ = describeErrno(quoted + ": socket(AF_UNIX, SOCK_DGRAM)", errno) + "; not notifying";
    return;
  }
  fd_ = fd;
  socket_name_ = name;
}

void ServiceNotifier::readWatchdog(const char* usec, const char* pid) {
  if (usec == nullptr) return;
  // sd_watchdog_enabled(3): the interval is for us unless WATCHDOG_PID names another process
  // (a child that inherited the environment must not ping on its parent's behalf).
  const std::uint64_t interval_us = parsePositive(
      usec, static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()) / 1000U);
  if (interval_us == 0) {
    if (!problem_.empty()) problem_ += "; ";
    problem_ += "WATCHDOG_USEC=\"" + std::string(usec) +
                "\": not a positive number of microseconds; no watchdog";
    return;
  }
  if (pid != nullptr) {
    const std::uint64_t watchdog_pid =
        parsePositive(pid, static_cast<std::uint64_t>(std::numeric_limits<pid_t>::max()));
    if (watchdog_pid == 0) {
      if (!problem_.empty()) problem_ += "; ";
      problem_ += "WATCHDOG_PID=\"" + std::string(pid) + "\": not a process id; no watchdog";
      return;
    }
    if (watchdog_pid != static_cast<std::uint64_t>(::getpid())) return;  // not ours: silent
  }
  watchdog_interval_ns_ = static_cast<std::int64_t>(interval_us) * 1000;
}

ServiceNotifier::~ServiceNotifier() {
  close();
}

ServiceNotifier::ServiceNotifier(ServiceNotifier&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      address_(other.address_),
      address_length_(other.address_length_),
      watchdog_interval_ns_(other.watchdog_interval_ns_),
      sent_(other.sent_),
      failures_(other.failures_),
      last_error_(other.last_error_),
      problem_(std::move(other.problem_)),
      socket_name_(std::move(other.socket_name_)) {}

ServiceNotifier& ServiceNotifier::operator=(ServiceNotifier&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = std::exchange(other.fd_, -1);
    address_ = other.address_;
    address_length_ = other.address_length_;
    watchdog_interval_ns_ = other.watchdog_interval_ns_;
    sent_ = other.sent_;
    failures_ = other.failures_;
    last_error_ = other.last_error_;
    problem_ = std::move(other.problem_);
    socket_name_ = std::move(other.socket_name_);
  }
  return *this;
}

void ServiceNotifier::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool ServiceNotifier::send(std::string_view raw) noexcept {
  if (fd_ < 0) return false;
  if (raw.empty() || raw.size() > kMaxDatagramBytes) {
    // systemd drops an over-long datagram whole; an empty one says nothing.
    last_error_ = raw.empty() ? EINVAL : EMSGSIZE;
    ++failures_;
    return false;
  }
  iovec part{const_cast<char*>(raw.data()), raw.size()};  // sendmsg only reads it
  msghdr message{};
  message.msg_name = &address_;
  message.msg_namelen = address_length_;
  message.msg_iov = &part;
  message.msg_iovlen = 1;
  // Not connected: each datagram is addressed, so a notify socket that systemd re-created
  // (daemon-reexec) is reached again without reopening anything.
  for (int attempt = 0; attempt < 3; ++attempt) {
    if (::sendmsg(fd_, &message, MSG_DONTWAIT | MSG_NOSIGNAL) >= 0) {
      ++sent_;
      return true;
    }
    if (errno != EINTR) break;
  }
  last_error_ = errno;
  ++failures_;
  return false;
}

bool ServiceNotifier::sendWithStatus(std::string_view head, std::string_view status) noexcept {
  static_assert(kReadyWithStatus.size() + kMaxStatusBytes <= std::tuple_size_v<decltype(buffer_)>);
  if (fd_ < 0) return false;
  const std::size_t kept = utf8Prefix(status, kMaxStatusBytes);
  std::memcpy(buffer_.data(), head.data(), head.size());
  char* text = buffer_.data() + head.size();
  for (std::size_t i = 0; i < kept; ++i) {
    const auto c = static_cast<unsigned char>(status[i]);
    text[i] = (c < 0x20U || c == 0x7FU) ? ' ' : status[i];
  }
  return send(std::string_view(buffer_.data(), head.size() + kept));
}

bool ServiceNotifier::ready(std::string_view status) noexcept {
  if (status.empty()) return send(kReady);
  return sendWithStatus(kReadyWithStatus, status);
}

bool ServiceNotifier::status(std::string_view text) noexcept {
  return sendWithStatus(kStatus, text);
}

bool ServiceNotifier::watchdog() noexcept {
  return send("WATCHDOG=1");
}

bool ServiceNotifier::reloading() noexcept {
  return send("RELOADING=1");
}

bool ServiceNotifier::stopping() noexcept {
  return send("STOPPING=1");
}

}  // namespace walker::hal
