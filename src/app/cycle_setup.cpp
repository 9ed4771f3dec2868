#include "walker/app/cycle_setup.hpp"

#include "walker/app/fall_model_file.hpp"

namespace walker::app {

std::vector<std::string> trackControllerNames() {
  return {"mpc", "tracking"};
}

control::SupervisorParams supervisorParams(const WalkerConfig& c, bool hold_idle) {
  const SupervisorConfig& sc = c.supervisor;
  control::SupervisorParams sp;
  sp.imu_timeout_s = sc.imu_timeout_s;
  sp.speed_timeout_s = sc.speed_timeout_s;
  sp.pose_timeout_s = sc.pose_timeout_s;
  sp.drive_timeout_s = sc.drive_timeout_s;
  sp.solver_failure_streak = sc.solver_failure_streak;
  sp.overrun_streak = c.loop.overrun_streak;
  sp.crc_storm_errors = sc.crc_storm_errors;
  sp.crc_storm_window_s = sc.crc_storm_window_s;
  sp.fall_guard = sc.fall_guard;
  sp.stop_hold_s = sc.fall_guard_stop_hold_s;
  sp.stop_timeout_s = c.stop.timeout_s;
  sp.hold_idle = hold_idle;
  return sp;
}

cycle::CycleSetup makeCycleSetup(const WalkerConfig& c, const std::string& config_path,
                                 const CycleOptions& o) {
  cycle::CycleSetup s;
  s.rate_hz = c.loop.rate_hz;
  s.imu_rate_hz = c.hal.imu.rate_hz;
  s.robot = c.robot;
  s.limits = c.limits;
  const std::string& track =
      o.track_controller.empty() ? c.control.track_controller : o.track_controller;
  if (track == "mpc") {
    s.track = cycle::TrackControllerKind::kMpc;
  } else if (track == "tracking") {
    s.track = cycle::TrackControllerKind::kTracking;
  } else {
    std::string known;
    for (const auto& n : trackControllerNames())
      known += (known.empty() ? "" : ", ") + n;
    throw ConfigError("unknown controller \"" + track + "\" (known: " + known + ")");
  }
  s.mpc = c.mpc;
  s.tracking = c.tracking;
  s.active = activeTrainingParams(c.active, c.loop.rate_hz, c.sim.seed);
  s.supervisor = supervisorParams(c, o.hold_idle);
  const SupervisorConfig& sc = c.supervisor;
  s.join = c.join;
  s.pacing = c.pacing;
  s.trigger = c.trigger;
  s.caution = c.caution;
  s.plausibility = c.plausibility;
  if (!cycle::parseGuardReference(sc.fall_guard_reference, s.guard))
    throw ConfigError("supervisor.fall_guard_reference: unknown \"" + sc.fall_guard_reference +
                      "\"");
  s.guard_decel_mps2 = sc.fall_guard_decel_mps2;
  s.stop.decel_mps2 = c.stop.decel_mps2;
  s.stop.angular_decel_rps2 = c.stop.angular_decel_rps2;
  s.stop.at_rest_speed_mps = sc.at_rest_speed_mps;
  s.stop.at_rest_rate_rps = sc.at_rest_rate_rps;
  s.psr = psrOptions(c.psr, c.loop.rate_hz);
  const predict::PsrEmbedding initial = initialEmbedding(c.psr, c.loop.rate_hz);
  for (std::size_t a = 0; a < 3; ++a) {
    s.psr_initial.axes[a] = initial;
    s.psr_initial.valid[a] = true;
  }
  if (c.fall.enabled && o.load_fall_model) {
    try {
      s.fall_model = loadFallModel(c.fall.model_file);
    } catch (const FallModelError& e) {
      throw FallModelError(config_path + ": fall.model_file: " + e.what());
    }
    try {
      applyFallThresholds(c.fall, *s.fall_model);
    } catch (const ConfigError& e) {
      throw ConfigError(config_path + ": " + e.what());
    }
  }
  s.fall = c.fall.predictorConfig();
  s.path = makePath(c.path);
  return s;
}

}  // namespace walker::app
