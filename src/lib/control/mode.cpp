#include "walker/control/mode.hpp"

namespace walker::control {

const char* toString(Mode m) noexcept {
  switch (m) {
    case Mode::kIdle:
      return "IDLE";
    case Mode::kTrack:
      return "TRACK";
    case Mode::kFallGuard:
      return "FALL_GUARD";
    case Mode::kActive:
      return "ACTIVE";
    case Mode::kSafeStop:
      return "SAFE_STOP";
  }
  return "UNKNOWN";
}

}  // namespace walker::control
