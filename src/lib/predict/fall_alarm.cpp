#include "walker/predict/fall_alarm.hpp"

#include <cmath>

namespace walker::predict {

int stepsFor(double seconds, double rate_hz) noexcept {
  return 1 + static_cast<int>(std::llround(seconds * rate_hz));
}

FallAlarm::FallAlarm(const FallAlarmParams& params, double rate_hz) noexcept
    : threshold_(static_cast<float>(params.threshold)),
      release_(static_cast<float>(params.release_threshold)),
      on_steps_(stepsFor(params.debounce_s, rate_hz)),
      off_steps_(stepsFor(params.release_s, rate_hz)) {}

FallAlarm::Event FallAlarm::update(float p) noexcept {
  Event e;
  if (!active_) {
    run_ = p >= threshold_ ? run_ + 1 : 0;  // debounce: consecutive steps at or above
    if (run_ >= on_steps_) {
      active_ = true;
      run_ = 0;
      e.onset = true;
      ++onsets_;
    }
  } else {
    run_ = p < release_ ? run_ + 1 : 0;  // hysteresis: a lower threshold, held, to clear
    if (run_ >= off_steps_) {
      active_ = false;
      run_ = 0;
      e.released = true;
    }
  }
  e.active = active_;
  return e;
}

void FallAlarm::reset() noexcept {
  active_ = false;
  run_ = 0;
}

}  // namespace walker::predict
