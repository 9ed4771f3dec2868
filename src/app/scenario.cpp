#include "walker/app/scenario.hpp"

namespace walker::app {

namespace {
/// Paper 001 §4's simulation case: the training path, X(0) = [3, 4, 0.9], V(0) = 0, the uncertain
/// COG offset, a leading patient who can walk the path's √2 m/s.
std::vector<std::string> activeOverrides() {
  return {"path.kind=\"training\"",
          "join.enabled=false",  // the paper's step start: the walker at X(0), the path at x_d(0)
          "sim.initial_pose=[3.0, 4.0, 0.9]", "sim.initial_velocity=[0.0, 0.0, 0.0]",
          "sim.randomize_cog=true", "sim.patient.leading=true", "sim.patient.max_speed_mps=2.0",
          "sim.incoordination.enabled=false",
          // The patient starts on the path 2.2 m from the walker, not in its frame: the walker
          // cannot estimate his lag from a known start (control/fall_trigger.hpp), so neither
          // the lag trigger nor the pacing can run here (docs/fall_prevention.md).
          "trigger.displacement_m=0.0", "pacing.enabled=false"};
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
      {"incoordination",
       "Monte-Carlo fall prevention: the elliptic path with a fatigue or stumble event at a "
       "random instant and severity, a random patient (mass, COG, cadence), sensor noise and "
       "plant mismatch per run",
       {"sim.incoordination.enabled=true", "sim.randomize_cog=true", "sim.randomize_patient=true"}},
      {"normal",
       "Monte-Carlo false alarms: the incoordination scenario's random patients, no event",
       {"sim.incoordination.enabled=false", "sim.randomize_cog=true",
        "sim.randomize_patient=true"}},
      {"recorded",
       "real SisFall trials of the fall model's validation and test subjects as the patient's "
       "chest IMU (--data, --subjects, --trials): the subject's walking, then a fall (the "
       "patient slows to a stop at the recorded impact) or a daily activity",
       {"sim.incoordination.enabled=false", "sim.randomize_cog=true",
        "sim.randomize_patient=true"}},
      {"paper",
       "the paper's own pace (s = 1, up to 2 m/s) and its step start X(0) = [20, 0, 0], "
       "dX(0) = [0, 1, 0] (no join); a patient who can walk that fast",
       {"path.kind=\"ellipse\"", "path.ellipse.pace=1.0", "sim.initial_pose=[20.0, 0.0, 0.0]",
        "sim.initial_velocity=[0.0, 1.0, 0.0]", "sim.patient.max_speed_mps=2.5",
        "sim.incoordination.enabled=false", "mpc.max_velocity=[2.5, 2.5, 1.0]",
        "plausibility.pose_max_speed_mps=3.5", "join.enabled=false"}},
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

void checkControllerName(const std::string& name) {
  for (const auto& n : controllerNames())
    if (n == name) return;
  std::string known;
  for (const auto& n : controllerNames())
    known += (known.empty() ? "" : ", ") + n;
  throw ConfigError("unknown controller \"" + name + "\" (known: " + known + ")");
}

SimSessionOptions sessionOptionsFor(const std::string& controller) {
  checkControllerName(controller);
  SimSessionOptions o;
  if (controller == "ilc") {
    o.start = control::Mode::kActive;  // TRACK's controller brakes at the end: the MPC
  } else {
    o.start = control::Mode::kTrack;
    o.cycle.track_controller = controller;
  }
  return o;
}

ScenarioRun runScenario(const WalkerConfig& config, const std::string& config_path,
                        const std::string& scenario, const std::string& controller, double seconds,
                        const std::string& telemetry_file, control::MpcQpObserver* qp_observer,
                        const CycleCallback& each) {
  SimSessionOptions o = sessionOptionsFor(controller);
  o.telemetry_file = telemetry_file;
  o.qp_observer = qp_observer;
  o.on_cycle = each;
  SimSession session(config, config_path, o);
  ScenarioRun run;
  run.scenario = scenario;
  run.controller = controller;
  run.seed = config.sim.seed;
  run.true_cog_offset_m = session.walker().plant().params().body.cog_offset_m;
  session.run(seconds);
  session.stop();  // every session ends as the daemon's does: stopped, forces released
  session.finish();
  run.summary = session.summary();
  run.events = session.events();
  run.start_error = session.startError();
  return run;
}

}  // namespace walker::app
