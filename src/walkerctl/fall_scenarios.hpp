#pragma once
// walkerctl scenario incoordination|normal|recorded: Monte-Carlo fall-prevention runs
// (app/monte_carlo.hpp), printed as text or as the documented JSON summary.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace walker::ctl {

struct FallScenarioOptions {
  std::string name;
  std::string config;
  double seconds = 60.0;
  std::optional<std::uint64_t> seed;
  int runs = 1;
  std::string controller = "psr-mpc";
  std::string baseline;  // run this controller on the same runs too, and compare
  std::vector<std::string> overrides;
  bool json = false;
  std::string plot;  // the figures of the first run (with the baseline beside it)
  int jobs = 0;      // 0: one per CPU
  // recorded: SisFall trials of the fall model's validation and test subjects
  std::string data = "../shared/data/sisfall";
  std::vector<std::string> subjects;  // empty: all of them
  std::vector<std::string> trials;    // activity codes (F01, D07); empty: all
};

/// True for the scenarios this command runs.
bool isFallScenario(const std::string& name);
/// Exit status as walkerctl's (commands.hpp); throws ConfigError for bad options.
int runFallScenarios(const FallScenarioOptions& o);

}  // namespace walker::ctl
