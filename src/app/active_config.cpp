#include "walker/app/active_config.hpp"

#include <cmath>

#include "walker/app/config_table.hpp"

namespace walker::app {

void readActive(ConfigReader& r, ActiveConfig& c, double rate_hz) {
  WalkerConfig all;
  all.active = c;
  readConfigKeys(r, all, "active.");
  c = all.active;
  checkActive(r, c, rate_hz);
}

void checkActive(ConfigReader& r, const ActiveConfig& c, double rate_hz) {
  const control::ActiveTrainingParams p = activeTrainingParams(c, rate_hz, 0);
  if (p.samples > control::kIlcMaxSamples)
    r.fail("active.repetition_s: " + std::to_string(p.samples) + " loop periods at loop.rate_hz " +
           "exceed the learning memory of " + std::to_string(control::kIlcMaxSamples) + " samples");
  if (p.patient_velocity_window > control::WalkingVelocityFilter::kMaxWindow)
    r.fail("active.decision.patient_velocity_window_s: " +
           std::to_string(p.patient_velocity_window) + " loop periods exceed the filter's " +
           std::to_string(control::WalkingVelocityFilter::kMaxWindow));
}

control::ActiveTrainingParams activeTrainingParams(const ActiveConfig& cfg, double rate_hz,
                                                   std::uint64_t seed) {
  control::ActiveTrainingParams p;
  p.ilc = cfg.ilc;
  p.decision = cfg.decision;
  p.period_s = 1.0 / rate_hz;
  p.samples = static_cast<std::size_t>(std::llround(cfg.repetition_s * rate_hz));
  p.patient_velocity_window =
      static_cast<std::size_t>(std::llround(cfg.patient_velocity_window_s * rate_hz));
  p.seed = seed;
  return p;
}

}  // namespace walker::app
