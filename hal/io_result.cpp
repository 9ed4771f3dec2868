#include "walker/hal/io_result.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <string_view>

namespace walker::hal {

const char* toString(IoStatus s) noexcept {
  switch (s) {
    case IoStatus::kOk:
      return "ok";
    case IoStatus::kWouldBlock:
      return "would_block";
    case IoStatus::kClosed:
      return "closed";
    case IoStatus::kError:
      return "error";
  }
  return "unknown";
}

const char* toString(DeviceState s) noexcept {
  switch (s) {
    case DeviceState::kClosed:
      return "closed";
    case DeviceState::kOpen:
      return "open";
    case DeviceState::kBackoff:
      return "backoff";
  }
  return "unknown";
}

bool underSeccompFilter() {
  // Read once: a filter, once installed, stays for the life of the process (and more may only be
  // added), so the first answer "yes" never goes stale; "no" could only change if this process
  // installed one itself later, which walkerd, walkerctl and walkersim never do.
  static const bool filtered = [] {
    std::ifstream status("/proc/self/status");
    for (std::string line; std::getline(status, line);)
      if (std::string_view(line).substr(0, 8) == "Seccomp:")
        return line.find('2') != std::string::npos;  // 0 none, 1 strict, 2 filter
    return false;
  }();
  return filtered;
}

std::string errnoText(int error) {
  std::string text = std::strerror(error);
  // walkerd.service answers every call its SystemCallFilter= refuses with EPERM (the unit's
  // SystemCallErrorNumber=), as does systemd-nspawn's own filter in a container: say so, since
  // "Operation not permitted" alone sends one looking for a missing permission.
  if (error == EPERM && underSeccompFilter())
    text +=
        " (refused by the service's system-call filter? this process runs under a seccomp "
        "filter)";
  return text;
}

std::string describeErrno(const std::string& what, int error) {
  return what + ": " + errnoText(error);
}

}  // namespace walker::hal
