// walker-soak: walkerd's loop on the simulated walker for many simulated hours, with faults
// injected every few simulated minutes (make soak; docs/soak.md).
//
//   walker-soak --config FILE [--set KEY=VALUE]... [--hours H | --minutes M] [--seed N]
//               [--fault-every S] [--warmup S] [--report-every S] [--max-rss-growth KIB]
//               [--max-overruns N] [--cpu-time] [--json FILE]
//
// Exit 0 when every check passed, 1 when one failed (each is named), 2 for a bad command line or
// configuration.
#include <cstdio>
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>

#include "soak.hpp"
#include "walker/app/config_reader.hpp"

int main(int argc, char** argv) {
  CLI::App app{"walker-soak - walkerd's loop for simulated hours with injected faults"};
  std::string config = "config/walkerd.toml";
  std::vector<std::string> overrides;
  double hours = 0.0;
  double minutes = 0.0;
  std::string json_file;
  walker::soak::SoakOptions o;
  app.add_option("--config", config, "configuration file")->capture_default_str();
  app.add_option("--set", overrides, "override a key: --set sim.seed=3 (TOML value)");
  auto* h =
      app.add_option("--hours", hours, "simulated hours (default 24)")->check(CLI::PositiveNumber);
  app.add_option("--minutes", minutes, "simulated minutes instead")
      ->check(CLI::PositiveNumber)
      ->excludes(h);
  app.add_option("--seed", o.seed, "the operator's and the faults' draws")->capture_default_str();
  app.add_option("--fault-every", o.fault_every_s, "mean simulated seconds between faults")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--warmup", o.warmup_s, "memory growth is judged from the RSS after S seconds")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--report-every", o.report_every_s, "an RSS sample every S simulated seconds")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-rss-growth", o.max_rss_growth_kib, "KiB the RSS may grow after the warm-up")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--max-overruns", o.max_overruns,
                 "fail above N compute-budget overruns (default: report only)");
  app.add_flag("--cpu-time", o.cpu_time,
               "time the cycles in thread CPU time (preemption not counted), not CLOCK_MONOTONIC");
  app.add_option("--json", json_file, "write the report as JSON to FILE");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (minutes > 0.0) o.simulated_s = minutes * 60.0;
  if (hours > 0.0) o.simulated_s = hours * 3600.0;
  try {
    const walker::app::WalkerConfig cfg = walker::app::loadConfig(config, overrides);
    const walker::soak::SoakResult r = walker::soak::runSoak(cfg, config, o);
    std::cout << walker::soak::reportText(r, o) << std::flush;
    if (!json_file.empty()) {
      std::ofstream out(json_file);
      out << walker::soak::reportJson(r, o);
      if (!out.flush()) {
        std::cerr << "walker-soak: " << json_file << ": cannot be written\n";
        return 1;
      }
    }
    return r.ok() ? 0 : 1;
  } catch (const walker::app::ConfigError& e) {
    if (e.problems().empty()) std::cerr << "walker-soak: " << e.what() << "\n";
    for (const auto& p : e.problems())
      std::cerr << "walker-soak: " << config << ": " << p << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "walker-soak: " << e.what() << "\n";
    return 2;
  }
}
