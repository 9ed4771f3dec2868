#include "walker/hal/io_result.hpp"

#include <cstring>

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

std::string describeErrno(const std::string& what, int error) {
  return what + ": " + std::strerror(error);
}

}  // namespace walker::hal
