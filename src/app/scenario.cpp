#include "walker/app/scenario.hpp"

#include "walker/control/ilc_controller.hpp"

namespace walker::app {

namespace {
/// Paper 001 §4's simulation case: the training path, X(0) = [3, 4, 0.9], V(0) = 0, the uncertain
/// COG offset, a leading patient who can walk the path's √2 m/s.
std::vector<std::string> activeOverrides() {
  return {"path.kind=\"training\"",
          "sim.initial_pose=[3.0, 4.0, 0.9]",
          "sim.initial_velocity=[0.0, 0.0, 0.0]",
          "sim.randomize_cog=true",
          "sim.patient.leading=true",
          "sim.patient.max_speed_mps=2.0",
          "sim.incoordination.enabled=false"};
}

/// The same case with Table 1's gains and σ = eᵗ (no cap within a repetition).
std::vector<std::string> activePaperOverrides() {
  std::vector<std::string> o = activeOverrides();
  o.insert(o.end(), {"active.ilc.omega=25.0", "active.ilc.r1=[35.0, 45.0, 24.0]",
                     "active.ilc.r2=[3.8, 5.0, 7.0]", "active.ilc.delta_z=0.05",
                     "active.ilc.sigma_max=1e9"});
  return o;
}
}  // namespace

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
      {"active",
       "active training (paper 001 §4): the patient leads on x_d = y_d = t + 2e^(-0.5t), "
       "theta_d = pi/4 from X(0) = [3, 4, 0.9], V(0) = 0, with an uncertain COG offset; "
       "--iterations K repetitions of the velocity decision + iterative learning control",
       activeOverrides()},
      {"active-paper",
       "the active scenario with paper 001 Table 1's gains (omega 25, R1 diag(35, 45, 24), "
       "R2 diag(3.8, 5, 7)) and sigma = e^t: what they do to a walker with 60 N wheels",
       activePaperOverrides()},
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
  return {"tracking", "mpc", "ilc"};
}

std::unique_ptr<control::WheelController> makeController(const std::string& name,
                                                         const model::RobotModel& model,
                                                         const WalkerConfig& config) {
  if (name == "tracking")
    return std::make_unique<control::TrackingController>(model, config.tracking, config.limits);
  if (name == "mpc")
    return std::make_unique<control::MpcController>(model, config.mpc, config.limits);
  if (name == "ilc")  // active training (paper 001): velocity decision + learning control
    return std::make_unique<control::IlcController>(
        model, activeTrainingParams(config.active, config.loop.rate_hz, config.sim.seed),
        config.limits);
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
  sim::SimulatedWalker walker(config.sim, path.get());  // the path a leading patient walks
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
