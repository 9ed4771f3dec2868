#include "walker/app/fall_evaluation.hpp"

#include <optional>

#include "walker/predict/imu_mounting.hpp"

namespace walker::app {

FallTrialResult evaluateTrial(predict::FallPredictor& predictor, const SisFallTrial& trial) {
  FallTrialResult r;
  r.subject = trial.subject;
  r.activity = trial.activity;
  r.file = trial.file;
  r.fall = trial.isFall();
  r.malformed_lines = trial.malformed_lines;
  r.duration_s = static_cast<double>(trial.counts.size()) * 1e-9 * kSisFallSampleNs;
  predictor.reset();
  const std::uint64_t invalid_before = predictor.counters().invalid_samples;
  std::optional<std::int64_t> first_onset;
  for (std::size_t i = 0; i < trial.counts.size(); ++i) {
    const predict::FallUpdate u = predictor.push(trial.sample(i));
    if (u.status == predict::FallStatus::kStepped && u.probability > r.max_probability)
      r.max_probability = u.probability;
    if (u.onset) {
      r.alarm_onsets_s.push_back(static_cast<double>(u.t_ns) * 1e-9);
      if (!first_onset) first_onset = u.t_ns;
    }
  }
  r.invalid_samples = predictor.counters().invalid_samples - invalid_before;
  std::optional<std::int64_t> impact;
  if (r.fall) {
    impact = static_cast<std::int64_t>(trial.impactIndex()) * kSisFallSampleNs;
    r.impact_s = static_cast<double>(*impact) * 1e-9;
  }
  r.score = predict::scoreTrial(r.fall, first_onset, impact);
  return r;
}

FallEvaluation evaluateFallDirectory(const predict::FallModel& model, const std::string& dir,
                                     const std::vector<std::string>& subjects,
                                     const FallProgress& progress, const SisFallNote& note) {
  FallEvaluation ev;
  // The SisFall belt sensor's axes are mapped into the body frame by the predictor's mounting
  // rotation, exactly as a walker's IMU is configured ([fall] axis_map in walkerd.toml).
  predict::FallPredictorConfig cfg;
  cfg.body_from_sensor = predict::bodyFromSensor(predict::sisfallAxisMap(), Vec3::Zero());
  predict::FallPredictor predictor(model, cfg);
  predict::FallMetricsAccumulator totals;
  std::map<std::string, predict::FallMetricsAccumulator> per;
  const auto sources = listSisFallSources(dir, subjects);
  auto on_note = [&](const std::string& n) {
    ev.notes.push_back(n);
    if (note) note(n);
  };
  for (std::size_t s = 0; s < sources.size(); ++s) {
    readSisFallSource(
        sources[s],
        [&](SisFallTrial&& t) {
          FallTrialResult r = evaluateTrial(predictor, t);
          totals.add(r.fall, r.score);
          per[r.activity].add(r.fall, r.score);
          ev.trials.push_back(std::move(r));
          if (progress) progress(s, sources.size(), ev.trials.size());
        },
        on_note);
    if (progress) progress(s + 1, sources.size(), ev.trials.size());
  }
  ev.totals = totals.summary();
  for (const auto& [activity, acc] : per)
    ev.per_activity[activity] = acc.summary();
  return ev;
}

}  // namespace walker::app
