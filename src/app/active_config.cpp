#include "walker/app/active_config.hpp"

#include <cmath>

namespace walker::app {

void readActive(ConfigReader& r, ActiveConfig& c, double rate_hz) {
  r.number("active.repetition_s", c.repetition_s, Range::positive());
  r.number("active.settle_s", c.settle_s, Range::nonNegative());
  r.number("active.decision_settle_s", c.decision_settle_s, Range::nonNegative());
  r.string("active.learning_file", c.learning_file);

  control::VelocityDecisionParams& d = c.decision;
  r.number("active.decision.learning_rate", d.learning_rate);
  r.number("active.decision.discount", d.discount);
  r.number("active.decision.greedy_probability", d.greedy_probability);
  r.vec3("active.decision.step", d.step);
  r.vec3("active.decision.tolerance", d.tolerance);
  r.vec3("active.decision.limit", d.limit);
  r.boolean("active.decision.hold_when_matched", d.hold_when_matched);
  r.boolean("active.decision.follow_prescription", d.follow_prescription);
  r.number("active.decision.patient_velocity_window_s", c.patient_velocity_window_s,
           Range::closed(0.0, 10.0));
  if (auto e = d.validate(); !e.empty()) r.fail("active.decision." + e);

  control::IlcParams& g = c.ilc;
  r.number("active.ilc.omega", g.omega);
  r.vec3("active.ilc.r1", g.r1);
  r.vec3("active.ilc.r2", g.r2);
  r.number("active.ilc.varpi", g.varpi);
  r.number("active.ilc.learning_gain", g.learning_gain);
  r.number("active.ilc.delta_e", g.delta_e);
  r.number("active.ilc.delta_z", g.delta_z);
  r.number("active.ilc.sigma_max", g.sigma_max);
  r.vec3("active.ilc.eta_max", g.eta_max);
  r.boolean("active.ilc.freeze_when_saturated", g.freeze_when_saturated);
  r.number("active.ilc.learning_smoothing_s", g.learning_smoothing_s);
  r.boolean("active.ilc.track_decided_velocity", g.track_decided_velocity);
  if (auto e = g.validate(); !e.empty()) r.fail("active.ilc." + e);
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
