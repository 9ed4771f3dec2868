#include "walker/app/walker_config.hpp"

#include <fstream>
#include <sstream>

#include "walker/path/training_path.hpp"

namespace walker::app {

namespace {

void check(ConfigReader& r, const std::string& section, const std::string& problem) {
  if (!problem.empty()) r.fail(section + "." + problem);
}

void readRobot(ConfigReader& r, model::RobotParams& p) {
  r.number("robot.robot_mass_kg", p.robot_mass_kg);
  r.number("robot.patient_mass_kg", p.patient_mass_kg);
  r.number("robot.wheel_distance_m", p.wheel_distance_m);
  r.number("robot.inertia_kgm2", p.inertia_kgm2);
  r.number("robot.cog_offset_m", p.cog_offset_m);
  r.number("robot.cog_direction_rad", p.cog_direction_rad);
  check(r, "robot", p.validate());
}

void readLimits(ConfigReader& r, control::ForceLimits& l) {
  r.number("limits.max_force_n", l.max_force_n);
  r.number("limits.max_rate_nps", l.max_rate_nps);
  check(r, "limits", l.validate());
}

void readPath(ConfigReader& r, PathConfig& p) {
  r.string("path.kind", p.kind, {"ellipse", "line", "polyline", "csv", "training"});
  r.number("path.ellipse.semi_x_m", p.semi_x_m, Range::positive());
  r.number("path.ellipse.semi_y_m", p.semi_y_m, Range::positive());
  r.number("path.ellipse.pace", p.pace, Range::positive());
  r.number("path.ellipse.heading_rad", p.heading_rad);
  r.vec2("path.ellipse.centre_m", p.centre_m);
  r.vec2("path.line.start_m", p.start_m);
  r.number("path.line.direction_rad", p.direction_rad);
  r.number("path.line.length_m", p.length_m, Range::positive());
  r.number("path.line.heading_rad", p.heading_rad);
  r.number("path.speed_mps", p.speed_mps, Range::positive());
  r.vec3List("path.polyline.waypoints", p.waypoints);
  r.string("path.csv.file", p.file);
  r.vec2("path.training.start_m", p.training_start_m);
  r.vec2("path.training.final_velocity_mps", p.training_velocity_mps);
  r.number("path.training.rate_per_s", p.training_rate_per_s, Range::positive());
  r.number("path.training.heading_rad", p.training_heading_rad);
  if (p.kind == "polyline" && p.waypoints.size() < 2)
    r.fail("path.polyline.waypoints: a polyline needs at least 2 waypoints");
  if (p.kind == "csv" && p.file.empty()) r.fail("path.csv.file: required when path.kind = \"csv\"");
}

void readTracking(ConfigReader& r, control::TrackingGains& g) {
  r.vec3("controller.tracking.kp", g.kp);
  r.vec3("controller.tracking.kv", g.kv);
  check(r, "controller.tracking", g.validate());
}

void readMpc(ConfigReader& r, control::MpcParams& m) {
  r.integer("mpc.prediction_horizon", m.prediction_horizon, 1, control::kMpcMaxPredictionHorizon);
  r.integer("mpc.control_horizon", m.control_horizon, 1, control::kMpcMaxControlHorizon);
  r.vec3("mpc.velocity_weight", m.velocity_weight);
  r.number("mpc.force_rate_weight", m.force_rate_weight, Range::positive());
  r.number("mpc.slack_weight", m.slack_weight, Range::positive());
  r.number("mpc.max_slack", m.max_slack, Range::nonNegative());
  r.vec3("mpc.max_velocity", m.max_velocity);
  r.vec3("mpc.kp", m.kp);
  r.integer("mpc.max_iterations", m.max_iterations, 1, 100000);
  r.boolean("mpc.warm_start", m.warm_start);
  check(r, "mpc", m.validate());
}

void readMismatch(ConfigReader& r, MismatchConfig& m) {
  r.number("sim.plant.mass_scale", m.mass_scale, Range::closed(0.1, 10.0));
  r.number("sim.plant.inertia_scale", m.inertia_scale, Range::closed(0.1, 10.0));
  r.number("sim.plant.cog_offset_scale", m.cog_offset_scale, Range::closed(0.0, 10.0));
  r.number("sim.plant.cog_direction_offset_rad", m.cog_direction_offset_rad);
}

void readPatient(ConfigReader& r, sim::PatientParams& p) {
  const std::string s = "sim.patient.";
  r.vec2(s + "support_point_body_m", p.support_point_body);
  r.number(s + "support_radius_m", p.support_radius_m);
  r.number(s + "recovery_time_s", p.recovery_time_s);
  r.number(s + "max_speed_mps", p.max_speed_mps);
  r.number(s + "max_accel_mps2", p.max_accel_mps2);
  r.number(s + "follow_gain_per_s", p.follow_gain_per_s);
  r.number(s + "response_time_s", p.response_time_s);
  r.number(s + "yaw_gain_per_s", p.yaw_gain_per_s);
  r.number(s + "lean_rad", p.lean_rad);
  r.number(s + "lean_per_m", p.lean_per_m, Range::nonNegative());
  r.number(s + "chest_height_m", p.chest_height_m);
  r.number(s + "impact_angle_rad", p.impact_angle_rad);
  r.boolean(s + "leading", p.leading);
  r.number(s + "lead_pace", p.lead_pace);
  sim::GaitParams& g = p.gait;
  r.number(s + "gait.step_frequency_hz", g.step_frequency_hz);
  r.number(s + "gait.speed_oscillation", g.speed_oscillation, Range::closed(0.0, 1.0));
  r.number(s + "gait.lateral_sway_m", g.lateral_sway_m, Range::nonNegative());
  r.number(s + "gait.vertical_bounce_m", g.vertical_bounce_m, Range::nonNegative());
  r.number(s + "gait.pitch_oscillation_rad", g.pitch_oscillation_rad, Range::nonNegative());
  r.number(s + "gait.roll_oscillation_rad", g.roll_oscillation_rad, Range::nonNegative());
  r.number(s + "gait.yaw_oscillation_rad", g.yaw_oscillation_rad, Range::nonNegative());
  r.number(s + "gait.full_speed_mps", g.full_speed_mps);
}

void readIncoordination(ConfigReader& r, sim::IncoordinationParams& p) {
  const std::string s = "sim.incoordination.";
  r.boolean(s + "enabled", p.enabled);
  r.number(s + "earliest_s", p.earliest_s);
  r.number(s + "latest_s", p.latest_s);
  r.number(s + "stumble_probability", p.stumble_probability);
  r.number(s + "fatigue_fraction_min", p.fatigue_fraction_min);
  r.number(s + "fatigue_fraction_max", p.fatigue_fraction_max);
  r.number(s + "fatigue_ramp_min_s", p.fatigue_ramp_min_s);
  r.number(s + "fatigue_ramp_max_s", p.fatigue_ramp_max_s);
  r.number(s + "stumble_fraction", p.stumble_fraction);
  r.number(s + "stumble_min_s", p.stumble_min_s);
  r.number(s + "stumble_max_s", p.stumble_max_s);
  r.number(s + "stumble_recovery_s", p.stumble_recovery_s);
}

void readSensors(ConfigReader& r, sim::SensorParams& p) {
  const std::string s = "sim.sensors.";
  r.number(s + "imu.rate_hz", p.imu.rate_hz);
  r.number(s + "imu.accel_density_mps2", p.imu.accel_density_mps2);
  r.number(s + "imu.gyro_density_rps", p.imu.gyro_density_rps);
  r.number(s + "imu.accel_bias_sigma_mps2", p.imu.accel_bias_sigma_mps2);
  r.number(s + "imu.gyro_bias_sigma_rps", p.imu.gyro_bias_sigma_rps);
  r.number(s + "imu.angle_noise_rad", p.imu.angle_noise_rad);
  r.number(s + "camera_rate_hz", p.camera_rate_hz);
  r.number(s + "camera_position_noise_m", p.camera_position_noise_m);
  r.number(s + "camera_heading_noise_rad", p.camera_heading_noise_rad);
  r.number(s + "camera_velocity_noise_mps", p.camera_velocity_noise_mps);
  r.number(s + "camera_rate_noise_rps", p.camera_rate_noise_rps);
  r.number(s + "ir_rate_hz", p.ir_rate_hz);
  r.number(s + "ir_speed_noise_mps", p.ir_speed_noise_mps);
  r.number(s + "ir_rate_noise_rps", p.ir_rate_noise_rps);
}

void readSim(ConfigReader& r, sim::SimParams& p) {
  r.unsignedInteger("sim.seed", p.seed);
  r.integer("sim.base_rate_hz", p.base_rate_hz, 100, 100000);
  r.vec3("sim.initial_pose", p.initial.pose);
  r.vec3("sim.initial_velocity", p.initial.velocity);
  r.boolean("sim.randomize_cog", p.randomize_cog);
  r.number("sim.cog_offset_min_m", p.cog_offset_min_m);
  r.number("sim.cog_offset_max_m", p.cog_offset_max_m);
  r.boolean("sim.randomize_cadence", p.randomize_cadence);
  r.number("sim.plant.friction_ns_per_m", p.plant.friction_ns_per_m, Range::nonNegative());
  r.number("sim.plant.force_limit_n", p.plant.force_limit_n, Range::positive());
  r.number("sim.plant.force_rate_limit_nps", p.plant.force_rate_limit_nps, Range::positive());
  readPatient(r, p.patient);
  readIncoordination(r, p.incoordination);
  readSensors(r, p.sensors);
}

}  // namespace

WalkerConfig readConfig(const toml::table& root, const std::string& source) {
  ConfigReader r(root, source);
  WalkerConfig c;
  readRobot(r, c.robot);
  readLimits(r, c.limits);
  r.number("loop.rate_hz", c.loop.rate_hz, Range::closed(50.0, 1000.0));
  readPath(r, c.path);
  readTracking(r, c.tracking);
  readMpc(r, c.mpc);
  readMismatch(r, c.mismatch);
  readSim(r, c.sim);
  readActive(r, c.active, c.loop.rate_hz);
  readPsrConfig(r, c.psr);
  readFallConfig(r, c.fall);
  readHalConfig(r, c.hal);
  readWalkersimConfig(r, c.walkersim);

  // The plant is the controller's model with the configured mismatch applied.
  model::RobotParams& body = c.sim.plant.body;
  body = c.robot;
  body.robot_mass_kg *= c.mismatch.mass_scale;
  body.patient_mass_kg *= c.mismatch.mass_scale;
  body.inertia_kgm2 *= c.mismatch.inertia_scale;
  body.cog_offset_m *= c.mismatch.cog_offset_scale;
  body.cog_direction_rad += c.mismatch.cog_direction_offset_rad;
  if (c.robot.validate().empty()) {
    if (auto e = c.sim.validate(); !e.empty()) r.fail("sim." + e);
  }
  if (c.sim.base_rate_hz % static_cast<int>(c.loop.rate_hz) != 0 ||
      c.loop.rate_hz != static_cast<double>(static_cast<int>(c.loop.rate_hz)))
    r.fail("loop.rate_hz: must be an integer that divides sim.base_rate_hz");
  r.finish();
  return c;
}

WalkerConfig loadConfig(const std::string& path, const std::vector<std::string>& overrides) {
  toml::table root = loadTomlFile(path);
  for (const auto& o : overrides)
    applyOverride(root, o);
  return readConfig(root, path);
}

std::unique_ptr<path::Path> makePath(const PathConfig& cfg) {
  try {
    if (cfg.kind == "ellipse")
      return std::make_unique<path::EllipsePath>(cfg.semi_x_m, cfg.semi_y_m, cfg.pace,
                                                 cfg.heading_rad, cfg.centre_m);
    if (cfg.kind == "line")
      return std::make_unique<path::LinePath>(cfg.start_m, cfg.direction_rad, cfg.speed_mps,
                                              cfg.length_m, cfg.heading_rad);
    if (cfg.kind == "polyline") return path::SampledPath::polyline(cfg.waypoints, cfg.speed_mps);
    if (cfg.kind == "training")
      return std::make_unique<path::TrainingPath>(cfg.training_start_m, cfg.training_velocity_mps,
                                                  cfg.training_rate_per_s,
                                                  cfg.training_heading_rad);
    if (cfg.kind == "csv") {
      std::ifstream in(cfg.file);
      if (!in) throw ConfigError(cfg.file + ": cannot open path file");
      std::vector<path::SampledPath::Knot> knots;
      std::string line;
      int lineno = 0;
      while (std::getline(in, line)) {
        ++lineno;
        if (line.empty() || line[0] == '#') continue;
        std::istringstream ls(line);
        double v[4];
        char comma = 0;
        ls >> v[0] >> comma >> v[1] >> comma >> v[2] >> comma >> v[3];
        if (!ls) {
          if (lineno == 1) continue;  // a header line
          throw ConfigError(cfg.file + ":" + std::to_string(lineno) +
                            ": expected t_s,x_m,y_m,theta_rad");
        }
        knots.push_back({v[0], Vec3(v[1], v[2], v[3])});
      }
      return std::make_unique<path::SampledPath>(std::move(knots));
    }
  } catch (const std::invalid_argument& e) {
    throw ConfigError(std::string("path: ") + e.what());
  }
  throw ConfigError("path.kind: unknown kind \"" + cfg.kind + "\"");
}

}  // namespace walker::app
