#include "walker/app/scenario.hpp"

namespace walker::app {

const std::vector<ScenarioDefinition>& scenarios() {
  static const std::vector<ScenarioDefinition> list = {
      {"ellipse",
       "elliptic path (paper 000 eq. 35) at the configured pace, no incoordination",
       {"sim.incoordination.enabled=false"}},
      {"fall",
       "elliptic path with a speed-incoordination event (paper 000 §3.3): fatigue or stumble "
       "at a random instant",
       {"sim.incoordination.enabled=true"}},
      {"paper",
       "the paper's own pace (s = 1, up to 2 m/s) and start X(0) = [20, 0, 0], dX(0) = [0, 1, 0]; "
       "a patient who can walk that fast",
       {"path.kind=\"ellipse\"", "path.ellipse.pace=1.0", "sim.initial_pose=[20.0, 0.0, 0.0]",
        "sim.initial_velocity=[0.0, 1.0, 0.0]", "sim.patient.max_speed_mps=2.5",
        "sim.incoordination.enabled=false", "mpc.max_velocity=[2.5, 2.5, 1.0]"}},
  };
  return list;
}

const ScenarioDefinition& findScenario(const std::string& name) {
  for (const auto& s : scenarios())
    if (s.name == name) return s;
  std::string known;
  for (const auto& s : scenarios())
    known += (known.empty() ? "" : ", ") + s.name;
  throw ConfigError("unknown scenario \"" + name + "\" (known: " + known + ")");
}

std::vector<std::string> controllerNames() {
  return {"tracking", "mpc"};
}

std::unique_ptr<control::WheelController> makeController(const std::string& name,
                                                         const model::RobotModel& model,
                                                         const WalkerConfig& config) {
  if (name == "tracking")
    return std::make_unique<control::TrackingController>(model, config.tracking, config.limits);
  if (name == "mpc")
    return std::make_unique<control::MpcController>(model, config.mpc, config.limits);
  std::string known;
  for (const auto& n : controllerNames())
    known += (known.empty() ? "" : ", ") + n;
  throw ConfigError("unknown controller \"" + name + "\" (known: " + known + ")");
}

ScenarioRun runScenario(const WalkerConfig& config, const std::string& scenario,
                        const std::string& controller, double seconds,
                        telemetry::TelemetrySink* sink, control::MpcQpObserver* qp_observer) {
  const model::RobotModel model(config.robot);
  auto ctrl = makeController(controller, model, config);
  auto path = makePath(config.path);
  if (auto* mpc = dynamic_cast<control::MpcController*>(ctrl.get())) {
    mpc->setPath(path.get());
    mpc->setQpObserver(qp_observer);
  }
  sim::SimulatedWalker walker(config.sim);
  sim::ClosedLoop loop(walker, *ctrl, *path, config.loop.rate_hz);
  ScenarioRun run;
  run.scenario = scenario;
  run.controller = controller;
  run.seed = config.sim.seed;
  run.true_cog_offset_m = walker.plant().params().body.cog_offset_m;
  run.summary = loop.run(seconds, sink);
  return run;
}

}  // namespace walker::app
