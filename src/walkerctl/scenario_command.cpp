// walkerctl scenario NAME: closed-loop runs on the in-process simulated walker.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "fall_scenarios.hpp"
#include "walker/app/active_training.hpp"
#include "walker/app/fall_model_file.hpp"
#include "walker/app/qp_dump.hpp"
#include "walker/app/qp_json.hpp"
#include "walker/app/scenario.hpp"
#include "walker/app/telemetry_file.hpp"

namespace walker::ctl {

namespace {

struct Options {
  std::string name;
  std::string config = "config/walkerd.toml";
  double seconds = 60.0;
  std::optional<std::uint64_t> seed;
  int seeds = 1;
  std::string controller = "tracking";
  std::string telemetry;
  std::string dump_qp;
  std::vector<std::string> overrides;
  bool json = false;
  // scenario active (paper 001): repetitions, plots, side-by-side controller, learning file
  int iterations = 10;
  std::string plot;
  std::string compare;
  std::string learning;
  bool controller_given = false;
  // Monte-Carlo fall scenarios (incoordination, normal, recorded)
  int runs = 1;
  std::string baseline;
  int jobs = 0;
  std::string data = "../shared/data/sisfall";
  std::vector<std::string> subjects;
  std::vector<std::string> trials;
};

nlohmann::json toJson(const app::ScenarioRun& r) {
  const sim::RunSummary& s = r.summary;
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json j;
  j["scenario"] = r.scenario;
  j["controller"] = r.controller;
  j["seed"] = r.seed;
  j["simulated_s"] = s.duration_s;
  j["cycles"] = s.cycles;
  j["completed"] = s.completed;
  if (!s.completed) j["error"] = s.error;
  j["true_cog_offset_m"] = r.true_cog_offset_m;
  j["incoordination"] = {{"kind", sim::toString(s.event.kind)},
                         {"onset_s", num(s.event.onset_s)},
                         {"fraction", s.event.fraction},
                         {"duration_s", s.event.ramp_s}};
  j["fell"] = s.fall.fell;
  j["fall_onset_s"] = num(s.fall.onset_s);
  j["impact_s"] = num(s.fall.impact_s);
  j["settle_s"] = s.settle_s;
  j["rms_position_error_m"] = s.rms_position_error_m;
  j["max_position_error_m"] = s.max_position_error_m;
  j["rms_velocity_error"] = {s.rms_velocity_error.x(), s.rms_velocity_error.y(),
                             s.rms_velocity_error.z()};
  j["max_displacement_m"] = s.max_displacement_m;
  j["max_force_n"] = s.max_force_n;
  j["max_force_rate_nps"] = s.max_force_rate_nps;
  j["controller_faults"] = s.invalid_outputs;
  nlohmann::json events = nlohmann::json::array();
  for (const auto& e : r.events)
    events.push_back(app::describe(e));
  j["events"] = events;
  if (!r.start_error.empty()) j["start_error"] = r.start_error;
  return j;
}

void printText(const app::ScenarioRun& r) {
  const sim::RunSummary& s = r.summary;
  std::printf("scenario %s, controller %s, seed %llu: %.1f s simulated (%ld cycles)\n",
              r.scenario.c_str(), r.controller.c_str(), static_cast<unsigned long long>(r.seed),
              s.duration_s, s.cycles);
  if (!s.completed) std::printf("  SIMULATION STOPPED: %s\n", s.error.c_str());
  if (!r.start_error.empty()) std::printf("  START FAILED: %s\n", r.start_error.c_str());
  for (const auto& e : r.events)
    std::printf("  %s\n", app::describe(e).c_str());
  if (s.event.kind == sim::IncoordinationKind::kNone) {
    std::printf("  incoordination: none\n");
  } else {
    std::printf("  incoordination: %s at %.2f s (achievable speed to %.0f %% over %.2f s)\n",
                sim::toString(s.event.kind), s.event.onset_s, 100.0 * s.event.fraction,
                s.event.ramp_s);
  }
  if (s.fall.fell) {
    std::printf("  patient: FELL - balance lost at %.2f s, impact at %.2f s\n", s.fall.onset_s,
                s.fall.impact_s);
  } else {
    std::printf("  patient: did not fall (max displacement from the support point %.3f m)\n",
                s.max_displacement_m);
  }
  std::printf(
      "  tracking after %.0f s: RMS position error %.4f m (max %.4f m); RMS velocity "
      "error x %.4f, y %.4f m/s, th %.4f rad/s\n",
      s.settle_s, s.rms_position_error_m, s.max_position_error_m, s.rms_velocity_error.x(),
      s.rms_velocity_error.y(), s.rms_velocity_error.z());
  std::printf(
      "  forces: max |f| %.1f N, max |df/dt| %.0f N/s; controller faults %ld; true COG "
      "offset %.3f m\n",
      s.max_force_n, s.max_force_rate_nps, s.invalid_outputs, r.true_cog_offset_m);
}

// The keys in the order of the documented format (ordered_json keeps insertion order).
nlohmann::ordered_json activeJson(const app::ActiveSession& s) {
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const auto& it : s.iterations)
    list.push_back({{"k", it.k},
                    {"rms_position_error_m", it.rms_position_error_m},
                    {"rms_velocity_error_mps", it.rms_velocity_error_mps},
                    {"max_force_n", it.max_force_n}});
  return list;
}

/// A percentage, or "-" where the controller has no such figure (no velocity decision).
std::string percent(double fraction) {
  if (std::isnan(fraction)) return "-";
  char buf[16];
  std::snprintf(buf, sizeof buf, "%.1f", 100.0 * fraction);
  return buf;
}

/// Metres with four decimals, or "-" where the controller has no such figure.
std::string metres(double m) {
  if (std::isnan(m)) return "-";
  char buf[24];
  std::snprintf(buf, sizeof buf, "%.4f", m);
  return buf;
}

void printActive(const app::ActiveSession& s, double settle_s, double decision_settle_s) {
  std::printf("active training, controller %s, seed %llu, true COG offset %.3f m\n",
              s.controller.c_str(), static_cast<unsigned long long>(s.seed), s.true_cog_offset_m);
  std::printf(
      "  errors after %.0f s (all: the whole repetition); in step: decided velocity within "
      "tau_v of the patient's after %.0f s, all axes (est: as the walker measures him, "
      "true: the simulator's), and per axis x/y/th (est), in %%; held: the rms position error "
      "that the velocity reference's departure from the path holds once z = 0 (eq. 8-9)\n",
      settle_s, decision_settle_s);
  std::printf(
      "   k  rms pos (m)  held (m)  max pos (m)  rms pos all (m)  rms vel vs patient (m/s)"
      "  max |f| (N)  in step est/true  x/y/th  saturated %%\n");
  for (const auto& it : s.iterations) {
    const std::string axes = percent(it.in_step_axis.x()) + "/" + percent(it.in_step_axis.y()) +
                             "/" + percent(it.in_step_axis.z());
    std::printf("  %2d  %11.4f  %8s  %11.4f  %15.4f  %24.4f  %11.1f  %8s/%-5s  %s  %s%s\n", it.k,
                it.rms_position_error_m, metres(it.rms_held_position_error_m).c_str(),
                it.max_position_error_m, it.rms_position_error_all_m, it.rms_velocity_error_mps,
                it.max_force_n, percent(it.in_step_fraction).c_str(),
                percent(it.in_step_true_fraction).c_str(), axes.c_str(),
                percent(it.saturated_fraction).c_str(), it.completed ? "" : "  SIMULATION STOPPED");
    if (!it.completed) std::printf("      %s\n", it.error.c_str());
  }
}

int runActive(const Options& o, app::WalkerConfig config) {
  if (o.seed) config.sim.seed = *o.seed;
  app::ActiveOptions a;
  a.config_path = o.config;
  a.iterations = o.iterations;
  a.controller = o.controller_given ? o.controller : "ilc";
  a.learning_file = o.learning;
  a.telemetry_dir = o.plot;
  if (!o.compare.empty()) app::checkControllerName(o.compare);  // refused before anything runs
  if (!o.plot.empty()) std::filesystem::create_directories(o.plot);
  const std::string file = o.learning.empty() ? config.active.learning_file : o.learning;
  a.notice = [](const std::string& m) {
    std::fprintf(stderr, "walkerctl scenario: %s\n", m.c_str());
  };
  a.progress = [&](const app::ActiveIteration& it) {
    std::fprintf(stderr, "walkerctl scenario: repetition %d done%s\n", it.k,
                 it.learned && !file.empty() ? (", learning saved to " + file).c_str() : "");
  };
  const app::ActiveSession session = app::runActiveTraining(config, a);
  std::optional<app::ActiveSession> other;
  if (!o.compare.empty()) {
    app::ActiveOptions b = a;
    b.controller = o.compare;
    b.learning_file.clear();
    app::WalkerConfig plain = config;
    plain.active.learning_file.clear();  // the comparison neither reads nor writes the learning
    b.notice = nullptr;
    b.progress = nullptr;
    other = app::runActiveTraining(plain, b);
  }
  if (o.json) {
    nlohmann::ordered_json j;
    j["iterations"] = activeJson(session);
    if (other)
      j["compare"] = {{"controller", other->controller}, {"iterations", activeJson(*other)}};
    std::cout << j.dump(2) << "\n";
  } else {
    printActive(session, config.active.settle_s, config.active.decision_settle_s);
    if (other) printActive(*other, config.active.settle_s, config.active.decision_settle_s);
  }
  if (!o.plot.empty() && app::plotActiveTraining(o.plot) != 0) {
    std::cerr << "walkerctl scenario: plotting into " << o.plot << " failed\n";
    return kExitFailure;
  }
  bool completed = true;
  for (const auto& it : session.iterations)
    completed = completed && it.completed;
  return completed ? kExitOk : kExitFailure;
}

int runFallCommand(const Options& o) {
  FallScenarioOptions f;
  f.name = o.name;
  f.config = o.config;
  f.seconds = o.seconds;
  f.seed = o.seed;
  f.runs = o.runs;
  if (o.controller_given) f.controller = o.controller;
  f.baseline = o.baseline;
  f.overrides = o.overrides;
  f.json = o.json;
  f.plot = o.plot;
  f.jobs = o.jobs;
  f.data = o.data;
  f.subjects = o.subjects;
  f.trials = o.trials;
  return runFallScenarios(f);
}

int runCommand(const Options& o) {
  const app::ScenarioDefinition& def = app::findScenario(o.name);
  if (isFallScenario(o.name)) return runFallCommand(o);
  std::vector<std::string> overrides = def.overrides;
  overrides.insert(overrides.end(), o.overrides.begin(), o.overrides.end());
  app::WalkerConfig config = app::loadConfig(o.config, overrides);
  if (o.name.rfind("active", 0) == 0) return runActive(o, config);  // active, active-paper
  const std::uint64_t first = o.seed.value_or(config.sim.seed);

  std::vector<app::ScenarioRun> runs;
  int fell = 0;
  app::checkControllerName(o.controller);
  for (int i = 0; i < o.seeds; ++i) {
    config.sim.seed = first + static_cast<std::uint64_t>(i);
    std::unique_ptr<app::QpDumpWriter> dump;
    if (!o.dump_qp.empty()) {
      if (o.controller != "mpc") throw app::ConfigError("--dump-qp needs --controller mpc");
      dump = std::make_unique<app::QpDumpWriter>(
          o.seeds > 1 ? o.dump_qp + "/seed_" + std::to_string(config.sim.seed) : o.dump_qp);
    }
    runs.push_back(app::runScenario(config, o.config, o.name, o.controller, o.seconds, o.telemetry,
                                    dump.get()));
    fell += runs.back().summary.fall.fell ? 1 : 0;
    if (!o.json) printText(runs.back());
  }
  bool all_completed = true;
  for (const auto& r : runs)
    all_completed = all_completed && r.summary.completed;
  if (o.json) {
    if (runs.size() == 1) {
      std::cout << toJson(runs.front()).dump(2) << "\n";
    } else {
      nlohmann::json j;
      j["runs"] = nlohmann::json::array();
      for (const auto& r : runs)
        j["runs"].push_back(toJson(r));
      j["fell"] = fell;
      j["of"] = runs.size();
      std::cout << j.dump(2) << "\n";
    }
  } else if (runs.size() > 1) {
    std::printf("patient fell in %d of %zu runs\n", fell, runs.size());
  }
  return all_completed ? kExitOk : kExitFailure;
}

}  // namespace

void addScenarioCommand(CLI::App& app, Action& run) {
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "scenario", "Run a closed-loop scenario on the in-process simulated walker");
  std::string names;
  for (const auto& s : app::scenarios())
    names += "\n  " + s.name + ": " + s.description;
  cmd->add_option("name", o->name, "Scenario:" + names)->required();
  cmd->add_option("--config", o->config, "Configuration file")->capture_default_str();
  cmd->add_option("--seconds", o->seconds, "Simulated duration")
      ->check(CLI::Range(0.01, 1e6))
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Random seed (default: sim.seed of the configuration)");
  cmd->add_option("--seeds", o->seeds, "Run this many consecutive seeds and count the falls")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--controller", o->controller, "Wheel controller")->capture_default_str();
  cmd->add_option("--telemetry", o->telemetry,
                  "Write the daemon's per-cycle telemetry here (CSV for *.csv, else binary, "
                  "*.wtl), and the simulator's truth beside it (FILE.truth.csv)");
  cmd->add_option("--dump-qp", o->dump_qp,
                  "Write every QP the mpc controller solves to DIR/qp_NNNNNN.json (not real-time)");
  cmd->add_option("--set", o->overrides, "Override a configuration key: key=value (TOML value)");
  cmd->add_flag("--json", o->json, "Print the summary as JSON");
  cmd->add_option("--iterations", o->iterations,
                  "active: repetitions of the training path to run (learning carries over)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--plot", o->plot,
                  "active: write per-repetition CSV and paper 001 Fig. 1-5 plots into DIR; "
                  "incoordination/normal/recorded: the first run's telemetry and paper 000 "
                  "Fig. 11-12 and the relative displacement (PNG)");
  cmd->add_option("--runs", o->runs,
                  "incoordination/normal/recorded: Monte-Carlo runs (run i is seed S + i; "
                  "controller psr-mpc, mpc or tracking, default psr-mpc)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--baseline", o->baseline,
                  "incoordination/normal/recorded: run this controller on the same runs too "
                  "and compare run by run (falls prevented, lead before its loss of balance)");
  cmd->add_option("--data", o->data, "recorded: the SisFall folder (archives or subject folders)")
      ->capture_default_str();
  cmd->add_option("--subjects", o->subjects,
                  "recorded: these of the fall model's validation and test subjects (default: "
                  "all of them)")
      ->delimiter(',');
  cmd->add_option("--trials", o->trials,
                  "recorded: these activities (F01,D07; default all): each is played after the "
                  "subject's own walking")
      ->delimiter(',');
  cmd->add_option("--jobs", o->jobs, "Monte-Carlo runs in parallel (default: one per CPU)")
      ->check(CLI::Range(1, 256));
  cmd->add_option("--compare", o->compare,
                  "active: run this controller on the same repetitions too, side by side");
  cmd->add_option(
      "--learning", o->learning,
      "active: learning file to resume from and save to (default active.learning_file)");
  cmd->callback([o, &run, cmd] {
    o->controller_given = cmd->get_option("--controller")->count() > 0;
    run = [o] {
      try {
        return runCommand(*o);
      } catch (const app::ConfigError& e) {
        std::cerr << "walkerctl scenario: " << e.what() << "\n";
        return kExitUsage;
      } catch (const app::FallModelError& e) {
        std::cerr << "walkerctl scenario: " << e.what() << "\n";
        return kExitUsage;
      } catch (const std::invalid_argument& e) {
        std::cerr << "walkerctl scenario: " << e.what() << "\n";
        return kExitUsage;
      } catch (const app::QpJsonError& e) {
        std::cerr << "walkerctl scenario: " << e.what() << "\n";
        return kExitFailure;
      }
    };
  });
}

}  // namespace walker::ctl
