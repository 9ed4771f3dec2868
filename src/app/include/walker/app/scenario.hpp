#pragma once
// Named closed-loop scenarios on the in-process simulated walker (used by `walkerctl scenario`,
// `make demo` and the acceptance tests). A scenario is a set of configuration overrides on top
// of the configuration file, so what it changes is visible and documented in one place.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "walker/app/walker_config.hpp"
#include "walker/control/wheel_controller.hpp"
#include "walker/model/robot_model.hpp"
#include "walker/sim/closed_loop.hpp"

namespace walker::app {

struct ScenarioDefinition {
  std::string name;
  std::string description;
  std::vector<std::string> overrides;  // "key=value", applied before the user's --set
};

/// ellipse (no incoordination), fall (speed incoordination), paper (pace 1, paper's start).
const std::vector<ScenarioDefinition>& scenarios();
/// Throws ConfigError for an unknown name.
const ScenarioDefinition& findScenario(const std::string& name);

/// Controllers selectable by name: "tracking", "mpc". Throws ConfigError for an unknown name.
std::unique_ptr<control::WheelController> makeController(const std::string& name,
                                                         const model::RobotModel& model,
                                                         const WalkerConfig& config);
std::vector<std::string> controllerNames();

struct ScenarioRun {
  std::string scenario;
  std::string controller;
  std::uint64_t seed = 0;
  double true_cog_offset_m = 0.0;
  sim::RunSummary summary;
};

/// Runs one closed loop for `seconds` with `config` (already carrying the scenario's
/// overrides). Records go to `sink` when given; every QP an "mpc" controller solves goes to
/// `qp_observer` when given (a dumping run is not real-time).
ScenarioRun runScenario(const WalkerConfig& config, const std::string& scenario,
                        const std::string& controller, double seconds,
                        telemetry::TelemetrySink* sink,
                        control::MpcQpObserver* qp_observer = nullptr);

}  // namespace walker::app
