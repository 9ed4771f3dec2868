#pragma once
// The daemon's and simulator's configuration. Every key is described once, in the
// configuration table (config_table.hpp), which fills these structs and generates the
// documented default file config/walkerd.toml from their defaults (a test keeps the committed
// file identical to it).
#include <memory>
#include <string>
#include <vector>

#include "walker/app/active_config.hpp"
#include "walker/app/config_reader.hpp"
#include "walker/app/daemon_config.hpp"
#include "walker/app/fall_config.hpp"
#include "walker/app/hal_config.hpp"
#include "walker/app/psr_config.hpp"
#include "walker/control/force_limits.hpp"
#include "walker/control/mpc_controller.hpp"
#include "walker/control/tracking_controller.hpp"
#include "walker/model/robot_params.hpp"
#include "walker/path/path.hpp"
#include "walker/sim/simulated_walker.hpp"

namespace walker::app {

struct LoopConfig {
  double rate_hz = 100.0;  // SPEC §2: 50–1000 Hz
  int overrun_streak = 5;  // consecutive deadline overruns that stop the walker (SAFE_STOP)
};

struct PathConfig {
  std::string kind = "ellipse";  // ellipse | line | polyline | csv
  // ellipse (paper 000 eq. 35)
  double semi_x_m = 20.0;
  double semi_y_m = 10.0;
  double pace = 4.0;
  double heading_rad = 0.7853981633974483;
  Vec2 centre_m = Vec2::Zero();
  // line
  Vec2 start_m = Vec2::Zero();
  double direction_rad = 0.0;
  double speed_mps = 0.3;
  double length_m = 10.0;
  // polyline: waypoints [x, y, θ], walked at speed_mps
  std::vector<Vec3> waypoints;
  // csv: columns t_s, x_m, y_m, theta_rad (a header line is allowed)
  std::string file;
  // training (paper 001 §4): x_d = start + v (t + (e^{−λt} − 1)/λ), θ_d constant
  Vec2 training_start_m = Vec2(2.0, 2.0);
  Vec2 training_velocity_mps = Vec2(1.0, 1.0);
  double training_rate_per_s = 0.5;
  double training_heading_rad = 0.7853981633974483;
};

/// How the simulated plant differs from the controller's model ([robot]): the controller must
/// never see its own model (SPEC §3).
struct MismatchConfig {
  double mass_scale = 1.0;  // robot and patient mass
  double inertia_scale = 1.0;
  double cog_offset_scale = 1.0;  // r₀
  double cog_direction_offset_rad = 0.0;
};

/// [sim.playback]: `walkerd --sim` plays one SisFall trial as the chest IMU (the `recorded`
/// scenario's playback, docs/simulator.md), e.g. to make recordings from real falls.
struct SimPlaybackConfig {
  std::string data;      // the SisFall folder ("" = the synthetic IMU)
  std::string subject;   // "SA04"
  std::string activity;  // "F01" … "D19"
  int trial = 1;         // R01 …
  double walk_s = 20.0;  // the subject's own walking before the event trial
};

struct WalkerConfig {
  model::RobotParams robot;
  control::ForceLimits limits;
  LoopConfig loop;
  PathConfig path;
  control::TrackingGains tracking;
  control::MpcParams mpc;
  MismatchConfig mismatch;
  sim::SimParams sim;  // sim.plant.body is derived from robot + mismatch by loadConfig
  SimPlaybackConfig playback;
  ActiveConfig active;
  PsrConfig psr;    // [psr]: PSR velocity prediction (psr_config.hpp)
  FallConfig fall;  // [fall]: the fall predictor's model file and IMU mounting
  HalConfig hal;
  WalkersimConfig walkersim;
  // The daemon's sections (daemon_config.hpp).
  ControlConfig control;
  SupervisorConfig supervisor;
  JoinConfig join;
  TriggerConfig trigger;
  CautionConfig caution;
  PlausibilityConfig plausibility;
  PacingConfig pacing;
  StopConfig stop;
  DaemonConfig daemon;
};

/// Reads and validates a configuration document through the table, then checks the rules that
/// span keys; throws ConfigError listing every problem, each naming its key.
WalkerConfig readConfig(const toml::table& root, const std::string& source);
/// Loads `path` (and the "key=value" overrides, applied in order) into a WalkerConfig.
WalkerConfig loadConfig(const std::string& path, const std::vector<std::string>& overrides = {});
/// The prescribed path of the configuration; throws ConfigError for an unusable path.
std::unique_ptr<path::Path> makePath(const PathConfig& cfg);

}  // namespace walker::app
