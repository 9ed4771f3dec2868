#include "walker/app/fall_evaluation.hpp"

#include <cmath>
#include <optional>

#include "walker/predict/imu_mounting.hpp"

namespace walker::app {

FallTrialResult evaluateTrial(predict::FallPredictor& predictor, const SisFallTrial& trial,
                              const TierLogic& logic) {
  FallTrialResult r;
  r.subject = trial.subject;
  r.activity = trial.activity;
  r.file = trial.file;
  r.fall = trial.isFall();
  r.malformed_lines = trial.malformed_lines;
  r.duration_s = static_cast<double>(trial.counts.size()) * 1e-9 * kSisFallSampleNs;
  predictor.reset();
  control::FallTrigger trigger(logic.trigger);
  control::RiskTier tier(logic.caution);
  const std::int64_t cycle_ns = std::llround(1e9 / logic.cycle_hz);
  const std::uint64_t invalid_before = predictor.counters().invalid_samples;
  std::optional<std::int64_t> first_guard, first_caution;
  bool guard = false, caution = false;
  for (std::size_t i = 0; i < trial.counts.size(); ++i) {
    const predict::FallUpdate u = predictor.push(trial.sample(i));
    if (u.status == predict::FallStatus::kStepped && u.probability > r.max_probability)
      r.max_probability = u.probability;
    // The cycle this sample belongs to ends with it when the next sample lies in the next one.
    const auto t = static_cast<std::int64_t>(i) * kSisFallSampleNs;
    const std::int64_t cycle = (t + cycle_ns - 1) / cycle_ns;
    if (i + 1 < trial.counts.size() && (t + kSisFallSampleNs + cycle_ns - 1) / cycle_ns == cycle)
      continue;
    control::FallTriggerInput in;
    in.dt_s = 1.0 / logic.cycle_hz;
    in.lstm_alarm = predictor.alarmActive();
    in.lean_fresh = true;
    in.lean_rad = predictor.tilt();
    const bool guard_now = trigger.update(in) != 0;
    control::RiskInput ri;
    ri.dt_s = in.dt_s;
    ri.acting = true;  // the walker is tracking: the tier may act
    ri.guard_sources = trigger.sources();
    ri.caution_alarm = predictor.cautionActive();
    ri.imu_fresh = u.status != predict::FallStatus::kInvalidInput;
    ri.lean_rad = trigger.lean();
    ri.lean_valid = std::isfinite(predictor.tilt());
    // In the daemon FALL_GUARD's evidence also ends the session; here the tier stays CAUTION or
    // higher while it lasts, and its episodes are counted as the recording goes on.
    const bool caution_now = tier.update(ri) != control::Tier::kNone;
    const double t_s = static_cast<double>(t) * 1e-9;
    if (guard_now && !guard) {
      r.alarm_onsets_s.push_back(t_s);
      if (!first_guard) first_guard = t;
    }
    if (caution_now && !caution) {
      r.caution_onsets_s.push_back(t_s);
      if (!first_caution) first_caution = t;
    }
    guard = guard_now;
    caution = caution_now;
  }
  r.invalid_samples = predictor.counters().invalid_samples - invalid_before;
  std::optional<std::int64_t> impact;
  if (r.fall) {
    impact = static_cast<std::int64_t>(trial.impactIndex()) * kSisFallSampleNs;
    r.impact_s = static_cast<double>(*impact) * 1e-9;
  }
  r.score = predict::scoreTrial(r.fall, first_guard, impact);
  r.caution_score = predict::scoreTrial(r.fall, first_caution, impact);
  return r;
}

FallEvaluation evaluateFallDirectory(const predict::FallModel& model, const std::string& dir,
                                     const std::vector<std::string>& subjects,
                                     const FallProgress& progress, const SisFallNote& note,
                                     const TierLogic& logic) {
  FallEvaluation ev;
  // The SisFall belt sensor's axes are mapped into the body frame by the predictor's mounting
  // rotation, exactly as a walker's IMU is configured ([fall] axis_map in walkerd.toml).
  predict::FallPredictorConfig cfg;
  cfg.body_from_sensor = predict::bodyFromSensor(predict::sisfallAxisMap(), Vec3::Zero());
  predict::FallPredictor predictor(model, cfg);
  predict::FallMetricsAccumulator totals, caution_totals;
  std::map<std::string, predict::FallMetricsAccumulator> per, caution_per;
  const auto sources = listSisFallSources(dir, subjects);
  auto on_note = [&](const std::string& n) {
    ev.notes.push_back(n);
    if (note) note(n);
  };
  for (std::size_t s = 0; s < sources.size(); ++s) {
    readSisFallSource(
        sources[s],
        [&](SisFallTrial&& t) {
          FallTrialResult r = evaluateTrial(predictor, t, logic);
          totals.add(r.fall, r.score);
          per[r.activity].add(r.fall, r.score);
          caution_totals.add(r.fall, r.caution_score);
          caution_per[r.activity].add(r.fall, r.caution_score);
          ev.trials.push_back(std::move(r));
          if (progress) progress(s, sources.size(), ev.trials.size());
        },
        on_note);
    if (progress) progress(s + 1, sources.size(), ev.trials.size());
  }
  ev.totals = totals.summary();
  for (const auto& [activity, acc] : per)
    ev.per_activity[activity] = acc.summary();
  ev.caution_totals = caution_totals.summary();
  for (const auto& [activity, acc] : caution_per)
    ev.caution_per_activity[activity] = acc.summary();
  return ev;
}

}  // namespace walker::app
