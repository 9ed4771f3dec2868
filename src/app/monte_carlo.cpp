#include "walker/app/monte_carlo.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

#include "walker/control/fall_trigger.hpp"
#include "walker/control/mode.hpp"
#include "walker/util/quantile.hpp"

namespace walker::app {

std::vector<std::string> fallControllerNames() {
  return {"psr-mpc", "mpc", "tracking"};
}

std::vector<std::string> fallControllerOverrides(const std::string& controller) {
  if (controller == "psr-mpc")
    return {"control.track_controller=\"mpc\"", "supervisor.fall_guard=true",
            "pacing.enabled=true"};
  if (controller == "mpc" || controller == "tracking")
    return {"control.track_controller=\"" + controller + "\"", "supervisor.fall_guard=false",
            "pacing.enabled=false"};
  std::string known;
  for (const auto& n : fallControllerNames())
    known += (known.empty() ? "" : ", ") + n;
  throw ConfigError("unknown controller \"" + controller + "\" (known: " + known + ")");
}

namespace {

/// Cycle by cycle: the alarm, FALL_GUARD's velocity error, the force limits.
struct RunWatcher {
  FallRun& run;
  control::ForceLimits limits;
  double dt_s;
  double impact_s;
  double event_start_s;
  bool caution = false;
  Vec4 last = Vec4::Zero();
  bool converged = false;  // FALL_GUARD: the walker has reached its reference once

  void operator()(const cycle::CycleOutput& out, const sim::TruthRecord& truth) {
    const telemetry::TelemetryRecord& r = out.record;
    if (std::isnan(run.alarm_s) && r.fall_alarm != 0) {
      run.alarm_s = r.t_s;
      run.alarm_sources = r.fall_alarm;
    }
    const auto mode = static_cast<control::Mode>(r.mode);
    const bool at_caution = r.risk_tier != 0;  // CAUTION or higher
    if (std::isnan(run.caution_s) && at_caution) {
      run.caution_s = r.t_s;
      run.caution_sources = r.risk_sources;
    }
    if (r.t_s >= event_start_s) {
      const bool tracking = mode == control::Mode::kTrack || mode == control::Mode::kActive;
      if (tracking) run.tracked_s += dt_s;
      if (tracking && r.risk_tier == 1) run.caution_time_s += dt_s;
      if (r.risk_tier == 1 && !caution) ++run.caution_entries;
      if (mode == control::Mode::kFallGuard) run.guard_after_start = true;
    }
    caution = r.risk_tier == 1;
    if (mode == control::Mode::kFallGuard) {
      if (std::isnan(run.guard_s)) run.guard_s = r.t_s;
      const Vec2 e = truth.velocity.head<2>() - r.patient_velocity_measured.head<2>();
      run.guard_sq_error += e.squaredNorm();
      run.guard_sq_error_walking +=
          (truth.velocity.head<2>() - truth.walking_velocity.head<2>()).squaredNorm();
      const Vec2 ref = r.ref_velocity.head<2>();
      if ((truth.velocity.head<2>() - ref).norm() < 0.05) converged = true;
      const bool held = ref.norm() < r.patient_velocity_measured.head<2>().norm() - 1e-9;
      if (converged && !held) {
        run.follow_sq_error += e.squaredNorm();
        ++run.follow_cycles;
      }
      ++run.guard_cycles;
    }
    const Vec4& f = out.force_n;
    constexpr double kSlack = 1e-9;
    const bool beyond =
        f.cwiseAbs().maxCoeff() > limits.max_force_n + kSlack ||
        ((f - last).cwiseAbs() / dt_s).maxCoeff() > limits.max_rate_nps * (1.0 + 1e-9) + kSlack;
    run.force_violations += beyond ? 1 : 0;
    last = f;
    if (!std::isnan(impact_s) && std::isnan(run.displacement_at_impact_m) && r.t_s >= impact_s)
      run.displacement_at_impact_m = truth.displacement_m;
  }
};

}  // namespace

FallRun runFallScenario(const WalkerConfig& config, const std::string& config_path,
                        const FallRunOptions& options) {
  FallRun run;
  run.seed = config.sim.seed;
  RunWatcher watch{run, config.limits, 1.0 / config.loop.rate_hz, options.impact_s,
                   options.event_start_s};
  const std::string track = options.controller == "tracking" ? "tracking" : "mpc";
  const ScenarioRun s = runScenario(config, config_path, options.scenario, track, options.seconds,
                                    options.telemetry_file, nullptr, std::ref(watch));
  const sim::RunSummary& m = s.summary;
  run.event = sim::toString(m.event.kind);
  run.event_s = m.event.kind == sim::IncoordinationKind::kNone ? kNoTime : m.event.onset_s;
  run.fell = m.fall.fell;
  run.onset_s = m.fall.onset_s;
  run.impact_s = m.fall.impact_s;
  run.max_relative_displacement_m = m.max_displacement_m;
  run.max_force_n = m.max_force_n;
  run.max_force_rate_nps = m.max_force_rate_nps;
  run.rms_position_error_m = m.rms_position_error_m;
  run.completed = m.completed && s.start_error.empty();
  run.error = !m.completed ? m.error : s.start_error;
  return run;
}

FallSummary summarize(const std::vector<FallRun>& runs, const std::vector<FallRun>& baseline,
                      const std::string& baseline_name, int skipped, double support_radius_m) {
  FallSummary s;
  s.runs = static_cast<int>(runs.size());
  s.skipped = skipped;
  s.baseline = baseline_name;
  double sq = 0.0, sq_walking = 0.0, sq_follow = 0.0;
  long follow = 0;
  long cycles = 0;
  std::vector<double> leads, at_impact, baseline_at_impact;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const FallRun& r = runs[i];
    if (!std::isnan(r.displacement_at_impact_m)) {
      ++s.impact_runs;
      s.within_radius += r.displacement_at_impact_m <= support_radius_m ? 1 : 0;
      at_impact.push_back(r.displacement_at_impact_m);
      if (!baseline.empty() && !std::isnan(baseline[i].displacement_at_impact_m))
        baseline_at_impact.push_back(baseline[i].displacement_at_impact_m);
    } else if (!r.source.empty() && r.event == "none") {
      ++s.activity_runs;
      s.activity_guard += std::isnan(r.guard_s) ? 0 : 1;
      s.activity_caution += r.caution_entries > 0 || r.guard_after_start ? 1 : 0;
    }
    s.caution_alarms += std::isnan(r.caution_s) ? 0 : 1;
    s.false_caution_alarms += !std::isnan(r.caution_s) && r.event == "none" ? 1 : 0;
    s.tracked_s += r.tracked_s;
    s.caution_time_s += r.caution_time_s;
    s.caution_entries += r.caution_entries;
    s.false_guard_after_start += r.guard_after_start && r.event == "none" ? 1 : 0;
    const bool event = r.event != "none";
    const bool alarm = !std::isnan(r.alarm_s);
    s.falls += r.fell ? 1 : 0;
    s.prevented += event && !r.fell ? 1 : 0;
    s.alarms += alarm ? 1 : 0;
    s.false_alarms += alarm && !event ? 1 : 0;
    s.max_relative_displacement_m =
        std::max(s.max_relative_displacement_m, r.max_relative_displacement_m);
    s.max_force_n = std::max(s.max_force_n, r.max_force_n);
    s.force_violations += r.force_violations;
    s.max_rms_position_error_m = std::max(s.max_rms_position_error_m, r.rms_position_error_m);
    sq += r.guard_sq_error;
    sq_walking += r.guard_sq_error_walking;
    sq_follow += r.follow_sq_error;
    follow += r.follow_cycles;
    cycles += r.guard_cycles;
    if (!baseline.empty()) {
      const FallRun& b = baseline[i];
      s.baseline_falls += b.fell ? 1 : 0;
      s.prevented_of_baseline_falls += b.fell && !r.fell ? 1 : 0;
      s.caused_falls += r.fell && !b.fell ? 1 : 0;
      if (b.fell && alarm) leads.push_back(b.onset_s - r.alarm_s);
    } else if (r.fell && alarm) {
      leads.push_back(r.onset_s - r.alarm_s);
    }
  }
  if (cycles > 0) {
    s.velocity_rmse_after_alarm = std::sqrt(sq / static_cast<double>(cycles));
    s.walking_velocity_rmse_after_alarm = std::sqrt(sq_walking / static_cast<double>(cycles));
  }
  if (follow > 0) s.following_velocity_rmse = std::sqrt(sq_follow / static_cast<double>(follow));
  s.median_displacement_at_impact_m = util::quantile(at_impact, 0.5);
  s.baseline_median_displacement_at_impact_m = util::quantile(baseline_at_impact, 0.5);
  s.leads = static_cast<int>(leads.size());
  if (!leads.empty()) {
    double sum = 0.0;
    for (const double l : leads)
      sum += l;
    s.mean_lead_s = sum / static_cast<double>(leads.size());
    s.lead_median_s = util::quantile(leads, 0.5);
    s.lead_p5_s = util::quantile(leads, 0.05);
  }
  return s;
}

}  // namespace walker::app
