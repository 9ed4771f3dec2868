#pragma once
// Named closed-loop scenarios on the in-process simulated walker (used by `walkerctl scenario`,
// `make demo` and the acceptance tests). A scenario is a set of configuration overrides on top
// of the configuration file, so what it changes is visible and documented in one place; it runs
// as a SimSession: the daemon's own cycle over the simulated HAL.
#include <cstdint>
#include <string>
#include <vector>

#include "walker/app/sim_session.hpp"
#include "walker/app/walker_config.hpp"

namespace walker::app {

struct ScenarioDefinition {
  std::string name;
  std::string description;
  std::vector<std::string> overrides;  // "key=value", applied before the user's --set
};

/// ellipse (no incoordination), fall (speed incoordination), paper (pace 1, paper's start),
/// active and active-paper (paper 001).
const std::vector<ScenarioDefinition>& scenarios();
/// Throws ConfigError for an unknown name.
const ScenarioDefinition& findScenario(const std::string& name);

/// Controllers selectable by name: "tracking" and "mpc" drive TRACK mode, "ilc" is ACTIVE
/// mode (paper 001's controller). Throws ConfigError for an unknown name.
void checkControllerName(const std::string& name);
std::vector<std::string> controllerNames();
/// What a controller name asks of a session: the mode it starts in and TRACK's controller.
SimSessionOptions sessionOptionsFor(const std::string& controller);

struct ScenarioRun {
  std::string scenario;
  std::string controller;
  std::uint64_t seed = 0;
  double true_cog_offset_m = 0.0;
  sim::RunSummary summary;
  std::vector<SessionEvent> events;
  std::string start_error;
};

/// Runs one session for `seconds` with `config` (already carrying the scenario's overrides).
/// Telemetry goes to `telemetry_file` (and the truth beside it) when not empty; every QP an
/// "mpc" controller solves goes to `qp_observer` when given (a dumping run is not real-time).
/// `each` sees every cycle's output and truth.
ScenarioRun runScenario(const WalkerConfig& config, const std::string& config_path,
                        const std::string& scenario, const std::string& controller, double seconds,
                        const std::string& telemetry_file = "",
                        control::MpcQpObserver* qp_observer = nullptr,
                        const CycleCallback& each = {});

}  // namespace walker::app
