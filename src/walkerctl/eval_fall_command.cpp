// walkerctl eval-fall --data DIR: the shipped fall predictor over SisFall-format trials, with the
// daemon's tier logic (FALL_GUARD and CAUTION) on top, as walkerd.toml configures it.
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "walker/app/config_reader.hpp"
#include "walker/app/fall_evaluation.hpp"
#include "walker/app/fall_model_file.hpp"
#include "walker/app/walker_config.hpp"

namespace walker::ctl {

namespace {

struct Options {
  std::string data;
  std::string config;  // empty: the configuration table's defaults (= config/walkerd.toml's)
  std::vector<std::string> overrides;
  std::string model = "config/fall_model.bin";  // with --config: that file's fall.model_file
  std::string subjects;                         // comma-separated
  bool json = false;
  bool quiet = false;
};

std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

nlohmann::ordered_json leadJson(const predict::LeadTimeSummary& l) {
  return {{"mean", l.mean}, {"median", l.median}, {"min", l.min}, {"p10", l.p10},
          {"p25", l.p25},   {"p75", l.p75},       {"p90", l.p90}};
}

nlohmann::ordered_json metricsJson(const predict::FallMetrics& m) {
  nlohmann::ordered_json j;
  j["trials"] = m.trials;
  j["falls"] = m.falls;
  j["adls"] = m.adls;
  j["tp"] = m.tp;
  j["fp"] = m.fp;
  j["fn"] = m.fn;
  j["tn"] = m.tn;
  j["precision"] = m.precision;
  j["sensitivity"] = m.sensitivity;
  j["specificity"] = m.specificity;
  j["f1"] = m.f1;
  j["lead_time_s"] = leadJson(m.lead_time_s);
  return j;
}

nlohmann::ordered_json perActivityJson(const std::map<std::string, predict::FallMetrics>& per) {
  nlohmann::ordered_json types = nlohmann::ordered_json::object();
  for (const auto& [activity, m] : per) {
    types[activity] = metricsJson(m);
    types[activity]["name"] = app::sisfallActivityName(activity);
  }
  return types;
}

/// The FALL_GUARD tier's totals at the top level (issue 4's object), CAUTION's under "caution".
nlohmann::ordered_json toJson(const app::FallEvaluation& ev) {
  nlohmann::ordered_json j = metricsJson(ev.totals);
  j["per_activity"] = perActivityJson(ev.per_activity);
  j["caution"] = metricsJson(ev.caution_totals);
  j["caution"]["per_activity"] = perActivityJson(ev.caution_per_activity);
  nlohmann::ordered_json per = nlohmann::ordered_json::array();
  for (const auto& t : ev.trials)
    per.push_back({{"file", t.file},
                   {"alarm_onsets_s", t.alarm_onsets_s},
                   {"caution_onsets_s", t.caution_onsets_s}});
  j["per_trial"] = std::move(per);
  return j;
}

void printTier(const char* title, const predict::FallMetrics& m,
               const std::map<std::string, predict::FallMetrics>& per) {
  std::printf("\n%s\n", title);
  // Falls first (which are missed, which are late: the lead's p10 and minimum), then the daily
  // activities (which raise false alarms).
  if (m.falls > 0)
    std::printf("%-4s %-42s %6s %4s %4s %4s  %s\n", "fall", "(SisFall type)", "trials", "TP", "FP",
                "FN", "sensitivity, lead time mean / p10 / min");
  for (const auto& [activity, a] : per)
    if (a.falls > 0)
      std::printf("%-4s %-42.42s %6d %4d %4d %4d  %5.1f %%, %.3f / %.3f / %.3f s\n",
                  activity.c_str(), std::string(app::sisfallActivityName(activity)).c_str(),
                  a.trials, a.tp, a.fp, a.fn, 100.0 * a.sensitivity, a.lead_time_s.mean,
                  a.lead_time_s.p10, a.lead_time_s.min);
  if (m.adls > 0)
    std::printf("\n%-4s %-42s %6s %4s %4s  %s\n", "ADL", "(SisFall activity)", "trials", "FP", "TN",
                "specificity");
  for (const auto& [activity, a] : per)
    if (a.falls == 0)
      std::printf("%-4s %-42.42s %6d %4d %4d  %5.1f %%\n", activity.c_str(),
                  std::string(app::sisfallActivityName(activity)).c_str(), a.trials, a.fp, a.tn,
                  100.0 * a.specificity);
  std::printf("\ntotal: %d trials (%d falls, %d ADLs): TP %d, FP %d, FN %d, TN %d\n", m.trials,
              m.falls, m.adls, m.tp, m.fp, m.fn, m.tn);
  std::printf("  precision   %6.2f %%   (paper 000: 95.2 %%)\n", 100.0 * m.precision);
  std::printf("  sensitivity %6.2f %%\n  specificity %6.2f %%\n  F1          %6.4f\n",
              100.0 * m.sensitivity, 100.0 * m.specificity, m.f1);
  const predict::LeadTimeSummary& l = m.lead_time_s;
  std::printf("  lead time   mean %.3f s, min %.3f s (true positives)\n", l.mean, l.min);
  std::printf("  percentiles p10 %.3f, p25 %.3f, median %.3f, p75 %.3f, p90 %.3f s\n", l.p10, l.p25,
              l.median, l.p75, l.p90);
}

void printPoint(const char* name, const predict::FallAlarmParams& a) {
  std::printf("  %-10s P >= %.2f for %.2f s, released below %.2f for %.2f s\n", name, a.threshold,
              a.debounce_s, a.release_threshold, a.release_s);
}

void printText(const app::FallEvaluation& ev, const std::string& model_path,
               const predict::FallModel& model) {
  std::printf("fall model %s: %.0f Hz, %d member%s\n", model_path.c_str(), model.rate_hz,
              model.members, model.members == 1 ? "" : "s");
  printPoint("FALL_GUARD", model.guard);
  printPoint("CAUTION", model.caution);
  printTier("FALL_GUARD tier (FALL_PREDICTED, and the lean when [trigger] enables it)", ev.totals,
            ev.per_activity);
  printTier("CAUTION tier (CAUTION or higher: a trial's first step at either tier)",
            ev.caution_totals, ev.caution_per_activity);
  if (!ev.notes.empty())
    std::printf("  %zu notes (skipped files, malformed lines) on stderr\n", ev.notes.size());
}

int run(const Options& o, bool model_given) {
  predict::FallModel model;
  app::TierLogic logic;
  std::string model_path;
  try {
    app::WalkerConfig config;
    if (o.config.empty()) {
      toml::table defaults;
      for (const auto& assignment : o.overrides)
        app::applyOverride(defaults, assignment);
      config = app::readConfig(defaults, "(the configuration's defaults)");
    } else {
      config = app::loadConfig(o.config, o.overrides);
    }
    model_path = o.config.empty() || model_given ? o.model : config.fall.model_file;
    model = app::loadFallModel(model_path);
    app::applyFallThresholds(config.fall, model);
    logic.trigger = config.trigger;
    logic.caution = config.caution;
    logic.cycle_hz = config.loop.rate_hz;
  } catch (const app::FallModelError& e) {
    std::cerr << "walkerctl eval-fall: " << e.what() << "\n";
    return kExitUsage;
  } catch (const app::ConfigError& e) {
    std::cerr << "walkerctl eval-fall: " << e.what() << "\n";
    return kExitUsage;
  }
  const bool tty = !o.quiet && isatty(STDERR_FILENO) == 1;
  auto progress = [&](std::size_t done, std::size_t total, std::size_t trials) {
    if (!tty) return;
    constexpr int kWidth = 30;
    const int filled = total ? static_cast<int>(kWidth * done / total) : kWidth;
    std::fprintf(stderr, "\r[%s%s] %zu/%zu sources, %zu trials", std::string(filled, '#').c_str(),
                 std::string(kWidth - filled, '.').c_str(), done, total, trials);
    if (done == total) std::fprintf(stderr, "\n");
  };
  auto note = [&](const std::string& n) {
    if (tty) std::fprintf(stderr, "\r%*s\r", 70, "");
    std::fprintf(stderr, "eval-fall: %s\n", n.c_str());
  };
  app::FallEvaluation ev;
  try {
    ev = app::evaluateFallDirectory(model, o.data, splitList(o.subjects), progress, note, logic);
  } catch (const std::runtime_error& e) {
    std::cerr << "walkerctl eval-fall: " << e.what() << "\n";
    return kExitUsage;
  }
  if (ev.trials.empty()) {
    std::cerr << "walkerctl eval-fall: no SisFall trials under " << o.data << "\n";
    return kExitUsage;
  }
  if (o.json) {
    std::cout << toJson(ev).dump() << "\n";
  } else {
    printText(ev, model_path, model);
  }
  return kExitOk;
}

}  // namespace

void addEvalFallCommand(CLI::App& app, Action& run_action) {
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "eval-fall",
      "Run the shipped fall predictor and the daemon's tier logic over SisFall-format trials "
      "(.tar.xz archives and subject folders of .txt files) and report, per tier, per-type "
      "results and the totals");
  cmd->add_option("--data", opts->data, "folder of SUBJECT.tar.xz archives or SUBJECT/ folders")
      ->required();
  cmd->add_option("--config", opts->config,
                  "configuration: the tiers' logic ([trigger], [caution], fall.*_threshold) and "
                  "its fall.model_file (default: the configuration's defaults, those of "
                  "config/walkerd.toml)");
  cmd->add_option("--set", opts->overrides, "Override a configuration key: key=value (TOML value)");
  CLI::Option* model = cmd->add_option("--model", opts->model,
                                       "fall-model file (default: --config's fall.model_file, "
                                       "else config/fall_model.bin)");
  cmd->add_option("--subjects", opts->subjects, "only these subjects, comma-separated (SA04,SE02)");
  cmd->add_flag("--json", opts->json, "print one JSON object instead of the table");
  cmd->add_flag("--quiet", opts->quiet, "no progress bar even on a terminal");
  cmd->callback([opts, model, &run_action] {
    const bool given = model->count() > 0;
    run_action = [opts, given] { return run(*opts, given); };
  });
}

}  // namespace walker::ctl
