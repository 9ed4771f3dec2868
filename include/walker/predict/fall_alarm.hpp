#pragma once
// The FALL_PREDICTED alarm (SPEC §4): threshold with debounce on the way up, hysteresis on the
// way down, counted in model steps. tools/fall/alarm.py is the same rule; the trainer chooses the
// threshold and debounce with it.
#include <cstdint>

#include "walker/predict/fall_model.hpp"

namespace walker::predict {

/// Consecutive steps a condition must hold: 1 + round(seconds · rate).
int stepsFor(double seconds, double rate_hz) noexcept;

class FallAlarm {
 public:
  FallAlarm() = default;
  FallAlarm(const FallAlarmParams& params, double rate_hz) noexcept;

  struct Event {
    bool active = false;    // FALL_PREDICTED after this step
    bool onset = false;     // it was raised by this step
    bool released = false;  // it was cleared by this step
  };

  /// One model step's probability. Raised when P ≥ threshold for on_steps consecutive steps;
  /// cleared when P < release_threshold for off_steps consecutive steps.
  Event update(float p) noexcept;
  void reset() noexcept;

  bool active() const noexcept { return active_; }
  int onSteps() const noexcept { return on_steps_; }
  int offSteps() const noexcept { return off_steps_; }
  std::uint64_t onsets() const noexcept { return onsets_; }

 private:
  float threshold_ = 0.5F;
  float release_ = 0.25F;
  int on_steps_ = 1;
  int off_steps_ = 1;
  int run_ = 0;
  bool active_ = false;
  std::uint64_t onsets_ = 0;
};

}  // namespace walker::predict
