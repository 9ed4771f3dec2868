#include "fall_scenarios.hpp"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "walker/app/monte_carlo.hpp"
#include "walker/app/recorded_trials.hpp"
#include "walker/app/tool_runner.hpp"
#include "walker/control/fall_trigger.hpp"

namespace walker::ctl {

namespace {

nlohmann::ordered_json num(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json();
}

std::string sourcesOf(std::uint8_t bits) {
  std::string s;
  const std::pair<std::uint8_t, const char*> names[] = {
      {control::kSourceLstm, "lstm"},
      {control::kSourceDisplacement, "displacement"},
      {control::kSourceSpeedGap, "speed_gap"},
      {control::kSourceLean, "lean"}};
  for (const auto& [bit, name] : names)
    if ((bits & bit) != 0) s += (s.empty() ? "" : "+") + std::string(name);
  return s;
}

nlohmann::ordered_json runJson(const app::FallRun& r, const app::FallRun* b) {
  nlohmann::ordered_json j;
  j["seed"] = r.seed;
  j["event"] = r.event;
  j["event_s"] = num(r.event_s);
  j["alarm_s"] = num(r.alarm_s);
  j["fell"] = r.fell;
  j["onset_s"] = num(r.onset_s);
  j["impact_s"] = num(r.impact_s);
  j["max_relative_displacement_m"] = r.max_relative_displacement_m;
  j["max_force_n"] = r.max_force_n;
  j["alarm_sources"] = sourcesOf(r.alarm_sources);
  j["guard_s"] = num(r.guard_s);
  j["caution_s"] = num(r.caution_s);
  j["caution_sources"] = sourcesOf(r.caution_sources);
  j["tracked_s"] = r.tracked_s;
  j["caution_time_s"] = r.caution_time_s;
  j["caution_entries"] = r.caution_entries;
  j["max_force_rate_nps"] = r.max_force_rate_nps;
  j["force_violations"] = r.force_violations;
  j["rms_position_error_m"] = r.rms_position_error_m;
  if (!std::isnan(r.displacement_at_impact_m))
    j["displacement_at_impact_m"] = r.displacement_at_impact_m;
  if (!r.source.empty()) j["source"] = r.source;
  if (!r.completed) j["error"] = r.error;
  if (b != nullptr) {
    j["baseline_fell"] = b->fell;
    j["baseline_onset_s"] = num(b->onset_s);
    j["baseline_max_relative_displacement_m"] = b->max_relative_displacement_m;
    if (b->fell && !std::isnan(r.alarm_s)) j["lead_s"] = b->onset_s - r.alarm_s;
  }
  return j;
}

nlohmann::ordered_json summaryJson(const app::FallSummary& s) {
  nlohmann::ordered_json j;
  j["runs"] = s.runs;
  j["falls"] = s.falls;
  j["prevented"] = s.prevented;
  j["alarms"] = s.alarms;
  j["false_alarms"] = s.false_alarms;
  j["caution_alarms"] = s.caution_alarms;
  j["false_caution_alarms"] = s.false_caution_alarms;
  const double hours = s.tracked_s / 3600.0;
  j["tiers"] = {{"tracked_hours", hours},
                {"caution_time_fraction", s.tracked_s > 0 ? s.caution_time_s / s.tracked_s : 0.0},
                {"caution_entries", s.caution_entries},
                {"caution_entries_per_hour", hours > 0 ? s.caution_entries / hours : 0.0},
                {"false_fall_guard", s.false_guard_after_start},
                {"false_fall_guard_per_hour", hours > 0 ? s.false_guard_after_start / hours : 0.0}};
  j["mean_lead_s"] = num(s.mean_lead_s);
  j["velocity_rmse_after_alarm"] = num(s.velocity_rmse_after_alarm);
  j["walking_velocity_rmse_after_alarm"] = num(s.walking_velocity_rmse_after_alarm);
  j["following_velocity_rmse"] = num(s.following_velocity_rmse);
  j["max_relative_displacement_m"] = s.max_relative_displacement_m;
  j["skipped"] = s.skipped;
  j["max_force_n"] = s.max_force_n;
  j["force_violations"] = s.force_violations;
  j["max_rms_position_error_m"] = s.max_rms_position_error_m;
  if (s.impact_runs + s.activity_runs > 0) {
    j["recorded"] = {{"fall_trials", s.impact_runs},
                     {"within_support_radius_at_impact", s.within_radius},
                     {"median_displacement_at_impact_m", num(s.median_displacement_at_impact_m)},
                     {"baseline_median_displacement_at_impact_m",
                      num(s.baseline_median_displacement_at_impact_m)},
                     {"activity_trials", s.activity_runs},
                     {"activity_trials_fall_guard", s.activity_guard},
                     {"activity_trials_caution", s.activity_caution}};
  }
  if (!s.baseline.empty()) {
    j["baseline"] = {{"controller", s.baseline},
                     {"falls", s.baseline_falls},
                     {"prevented_of_its_falls", s.prevented_of_baseline_falls},
                     {"caused_falls", s.caused_falls},
                     {"leads", s.leads},
                     {"lead_median_s", num(s.lead_median_s)},
                     {"lead_p5_s", num(s.lead_p5_s)}};
  }
  return j;
}

void printSummary(const FallScenarioOptions& o, const app::FallSummary& s) {
  std::printf("scenario %s, controller %s: %d runs (%d skipped)\n", o.name.c_str(),
              o.controller.c_str(), s.runs, s.skipped);
  std::printf("  falls %d, prevented %d (runs with an event and no fall)\n", s.falls, s.prevented);
  std::printf("  alarms %d, false alarms %d (alarm, no event); mean lead %.3f s\n", s.alarms,
              s.false_alarms, s.mean_lead_s);
  const double hours = s.tracked_s / 3600.0;
  std::printf(
      "  tiers: CAUTION or higher in %d runs (%d without an event); %.2f h tracked (from each "
      "run's event start): CAUTION %.2f %% of the time, %d episodes (%.1f per hour), "
      "FALL_GUARD without an event %d (%.2f per hour)\n",
      s.caution_alarms, s.false_caution_alarms, hours,
      s.tracked_s > 0 ? 100.0 * s.caution_time_s / s.tracked_s : 0.0, s.caution_entries,
      hours > 0 ? s.caution_entries / hours : 0.0, s.false_guard_after_start,
      hours > 0 ? s.false_guard_after_start / hours : 0.0);
  std::printf(
      "  in FALL_GUARD: |v_walker - v_patient| RMS %.4f m/s against the IR measurement, %.4f "
      "m/s against his walking velocity (the gait's sway removed); %.4f m/s against the IR "
      "once the walker has reached its reference, while the gentle stop does not hold it back\n",
      s.velocity_rmse_after_alarm, s.walking_velocity_rmse_after_alarm, s.following_velocity_rmse);
  std::printf(
      "  max relative displacement %.3f m; max |f| %.1f N; cycles beyond a force limit %ld; "
      "worst run's RMS position error in TRACK %.4f m\n",
      s.max_relative_displacement_m, s.max_force_n, s.force_violations, s.max_rms_position_error_m);
  if (s.impact_runs + s.activity_runs > 0) {
    std::printf(
        "  recorded falls: displacement at the recorded impact within the support radius in %d "
        "of %d, median %.3f m (baseline %.3f m); activities: FALL_GUARD in %d of %d, CAUTION "
        "in %d\n",
        s.within_radius, s.impact_runs, s.median_displacement_at_impact_m,
        s.baseline_median_displacement_at_impact_m, s.activity_guard, s.activity_runs,
        s.activity_caution);
  }
  if (!s.baseline.empty()) {
    std::printf(
        "  against %s on the same runs: it let %d fall, %d of them prevented here, %d falls "
        "caused here; lead before its loss of balance median %.3f s, 5th percentile %.3f s "
        "(%d runs)\n",
        s.baseline.c_str(), s.baseline_falls, s.prevented_of_baseline_falls, s.caused_falls,
        s.lead_median_s, s.lead_p5_s, s.leads);
  }
}

app::WalkerConfig configFor(const FallScenarioOptions& o, const std::string& controller) {
  const app::ScenarioDefinition& def = app::findScenario(o.name);
  std::vector<std::string> overrides = def.overrides;
  const std::vector<std::string> c = app::fallControllerOverrides(controller);
  overrides.insert(overrides.end(), c.begin(), c.end());
  overrides.insert(overrides.end(), o.overrides.begin(), o.overrides.end());
  return app::loadConfig(o.config, overrides);
}

/// Seconds a recorded case runs: to 3 s after the impact, or to the end of its recording.
constexpr double kAfterImpactS = 3.0;

/// Runs o.runs runs (or one per recorded case) from `first` with `controller` on `jobs`
/// threads; run i is seed first + i.
std::vector<app::FallRun> runAll(const FallScenarioOptions& o, const std::string& controller,
                                 const app::WalkerConfig& config, std::uint64_t first, int jobs,
                                 const std::string& plot_file,
                                 const std::vector<app::RecordedCase>& cases) {
  const int count = cases.empty() ? o.runs : static_cast<int>(cases.size());
  std::vector<app::FallRun> runs(static_cast<std::size_t>(count));
  std::atomic<int> next{0};
  // A run that cannot start (a model that does not load, say) stops them all; the first such
  // error is thrown here, on the caller's thread, after every worker has ended.
  std::mutex failure_lock;
  std::exception_ptr failure;
  auto worker = [&] {
    for (int i = next++; i < count; i = next++)
      try {
        app::WalkerConfig cfg = config;
        cfg.sim.seed = first + static_cast<std::uint64_t>(i);
        app::FallRunOptions ro;
        ro.scenario = o.name;
        ro.controller = controller;
        ro.seconds = o.seconds;
        if (i == 0) ro.telemetry_file = plot_file;
        std::string source;
        if (!cases.empty()) {
          const app::RecordedCase& c = cases[static_cast<std::size_t>(i)];
          app::applyRecorded(c, cfg.sim);
          ro.seconds = c.fall ? c.impact_s + kAfterImpactS : c.track->durationS();
          ro.impact_s = c.fall ? c.impact_s : app::kNoTime;
          ro.event_start_s = c.event_start_s;
          source = c.walking_source + " + " + c.event_source;
        }
        app::FallRun r = app::runFallScenario(cfg, o.config, ro);
        r.source = source;
        runs[static_cast<std::size_t>(i)] = std::move(r);
      } catch (...) {
        const std::lock_guard<std::mutex> hold(failure_lock);
        if (!failure) failure = std::current_exception();
        next = count;
      }
  };
  std::vector<std::thread> pool;
  for (int k = 1; k < jobs; ++k)
    pool.emplace_back(worker);
  worker();
  for (auto& t : pool)
    t.join();
  if (failure) std::rethrow_exception(failure);
  return runs;
}

std::vector<app::RecordedCase> loadCases(const FallScenarioOptions& o,
                                         const app::WalkerConfig& config, int& skipped) {
  for (const auto& subject : o.subjects)
    if (auto why = app::recordedSubjectProblem(subject); !why.empty())
      throw app::ConfigError("--subjects: " + why);
  app::RecordedPlayback playback;
  playback.body_from_sensor = config.fall.predictorConfig().body_from_sensor;
  playback.imu_rate_hz = config.sim.sensors.imu.rate_hz;
  std::vector<app::RecordedCase> cases;
  try {
    cases = app::loadRecordedCases(
        o.data, o.subjects, o.trials, app::kRecordedWalkS,
        [](const std::string& m) { std::fprintf(stderr, "walkerctl scenario: %s\n", m.c_str()); },
        skipped, playback);
  } catch (const std::runtime_error& e) {
    throw app::ConfigError(std::string("recorded: --data: ") + e.what());
  }
  if (cases.empty())
    throw app::ConfigError("recorded: no trial of the chosen subjects under " + o.data);
  return cases;
}

}  // namespace

bool isFallScenario(const std::string& name) {
  return name == "incoordination" || name == "normal" || name == "recorded";
}

int runFallScenarios(const FallScenarioOptions& o) {
  app::fallControllerOverrides(o.controller);  // refused before anything runs
  if (!o.baseline.empty()) app::fallControllerOverrides(o.baseline);
  const int cpus = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  const int jobs = std::max(1, std::min(o.jobs > 0 ? o.jobs : cpus, o.runs));
  const app::WalkerConfig config = configFor(o, o.controller);
  const std::uint64_t first = o.seed.value_or(config.sim.seed);
  std::string plot_main, plot_base;
  if (!o.plot.empty()) {
    std::filesystem::create_directories(o.plot);
    plot_main = o.plot + "/" + o.controller + ".csv";
    if (!o.baseline.empty()) plot_base = o.plot + "/" + o.baseline + ".csv";
  }
  std::vector<app::RecordedCase> cases;
  int skipped = 0;
  if (o.name == "recorded") cases = loadCases(o, config, skipped);
  const std::vector<app::FallRun> runs =
      runAll(o, o.controller, config, first, jobs, plot_main, cases);
  std::vector<app::FallRun> baseline;
  if (!o.baseline.empty())
    baseline = runAll(o, o.baseline, configFor(o, o.baseline), first, jobs, plot_base, cases);
  const app::FallSummary s =
      app::summarize(runs, baseline, o.baseline, skipped, config.sim.patient.support_radius_m);
  if (o.json) {
    nlohmann::ordered_json j = summaryJson(s);
    j["scenario"] = o.name;
    j["controller"] = o.controller;
    j["first_seed"] = first;
    nlohmann::ordered_json per = nlohmann::ordered_json::array();
    for (std::size_t i = 0; i < runs.size(); ++i)
      per.push_back(runJson(runs[i], baseline.empty() ? nullptr : &baseline[i]));
    j["per_run"] = per;
    std::cout << j.dump(2) << "\n";
  } else {
    printSummary(o, s);
  }
  bool completed = true;
  for (const auto& r : runs)
    completed = completed && r.completed;
  for (const auto& r : baseline)
    completed = completed && r.completed;
  if (!completed) std::cerr << "walkerctl scenario: a run did not complete (see \"error\")\n";
  if (!o.plot.empty()) {
    std::vector<std::string> args{o.plot, "--main", plot_main};
    if (!plot_base.empty()) args.insert(args.end(), {"--baseline", plot_base});
    if (app::runTool("plot_fall.py", args) != 0) {
      std::cerr << "walkerctl scenario: plotting into " << o.plot << " failed\n";
      return kExitFailure;
    }
  }
  return completed ? kExitOk : kExitFailure;
}

}  // namespace walker::ctl
