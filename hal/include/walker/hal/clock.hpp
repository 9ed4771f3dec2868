#pragma once
// The loop's time base (SPEC §2): absolute deadlines on a monotonic clock, so that the period
// never drifts by the time a cycle took. MonotonicClock is CLOCK_MONOTONIC with
// clock_nanosleep(TIMER_ABSTIME); the simulated HAL has a virtual clock that advances the
// simulation instead of sleeping (hal/sim_hal.hpp).
#include <cstdint>

namespace walker::hal {

class Clock {
 public:
  virtual ~Clock() = default;
  virtual std::int64_t nowNs() noexcept = 0;
  /// Returns at (or, for a late caller, immediately after) the absolute time `deadline_ns`.
  virtual void sleepUntil(std::int64_t deadline_ns) noexcept = 0;
};

class MonotonicClock final : public Clock {
 public:
  std::int64_t nowNs() noexcept override;
  /// clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME), resumed after signals (EINTR).
  void sleepUntil(std::int64_t deadline_ns) noexcept override;
};

}  // namespace walker::hal
