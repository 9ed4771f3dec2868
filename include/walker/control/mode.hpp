#pragma once
// Operating modes of the walker (SPEC §8). The numeric values are part of the telemetry format.
#include <cstddef>
#include <cstdint>

namespace walker::control {

enum class Mode : std::uint8_t {
  kIdle = 0,       // no force output
  kTrack = 1,      // follow the prescribed path
  kFallGuard = 2,  // a fall is predicted: follow the patient's predicted velocity
  kActive = 3,     // active training (paper 001)
  kSafeStop = 4,   // a fault: decelerate to standstill, then zero force, latched
};

inline constexpr std::size_t kModeCount = 5;

const char* toString(Mode m) noexcept;

}  // namespace walker::control
