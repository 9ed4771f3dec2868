#include "walker/app/walker_config.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "walker/app/config_table.hpp"
#include "walker/path/training_path.hpp"

namespace walker::app {

namespace {

void checkPath(ConfigReader& r, const PathConfig& p) {
  if (p.kind == "polyline" && p.waypoints.size() < 2)
    r.fail("path.polyline.waypoints: a polyline needs at least 2 waypoints");
  if (p.kind == "csv" && p.file.empty()) r.fail("path.csv.file: required when path.kind = \"csv\"");
}

bool divides(double rate_hz, int base_rate_hz) {
  if (!(rate_hz >= 1.0 && rate_hz <= base_rate_hz)) return false;
  return rate_hz == std::floor(rate_hz) && base_rate_hz % static_cast<int>(rate_hz) == 0;
}

/// The plant is the controller's model with the configured mismatch applied; the loop and the
/// sensors run on whole ticks of the plant's base rate.
void checkSim(ConfigReader& r, WalkerConfig& c) {
  model::RobotParams& body = c.sim.plant.body;
  body = c.robot;
  body.robot_mass_kg *= c.mismatch.mass_scale;
  body.patient_mass_kg *= c.mismatch.mass_scale;
  body.inertia_kgm2 *= c.mismatch.inertia_scale;
  body.cog_offset_m *= c.mismatch.cog_offset_scale;
  body.cog_direction_rad += c.mismatch.cog_direction_offset_rad;
  if (c.sim.cog_offset_min_m > c.sim.cog_offset_max_m)
    r.fail("sim.cog_offset_max_m: must be >= sim.cog_offset_min_m");
  if (c.robot.validate().empty()) r.crossCheck("sim.", c.sim.validate());
  if (!divides(c.loop.rate_hz, c.sim.base_rate_hz))
    r.fail("loop.rate_hz: must be an integer that divides sim.base_rate_hz");
  const sim::SensorParams& s = c.sim.sensors;
  for (const auto& [key, rate] : {std::pair{"sim.sensors.imu.rate_hz", s.imu.rate_hz},
                                  std::pair{"sim.sensors.camera_rate_hz", s.camera_rate_hz},
                                  std::pair{"sim.sensors.ir_rate_hz", s.ir_rate_hz}}) {
    if (!r.failed(key) && !divides(rate, c.sim.base_rate_hz))
      r.fail(std::string(key) + ": must be an integer that divides sim.base_rate_hz (" +
             std::to_string(c.sim.base_rate_hz) + " Hz)");
  }
}

/// The pose bound must let the walker make its own fastest motion (mpc.max_velocity).
void checkPlausibility(ConfigReader& r, const WalkerConfig& c) {
  const PlausibilityConfig& p = c.plausibility;
  const Vec3& v = c.mpc.max_velocity;
  if (p.pose_max_speed_mps < std::max(v.x(), v.y()))
    r.fail("plausibility.pose_max_speed_mps: " + std::to_string(p.pose_max_speed_mps) +
           " m/s is below mpc.max_velocity (" + std::to_string(std::max(v.x(), v.y())) +
           " m/s): the walker's own motion would be refused as a jump");
  if (p.pose_max_rate_rps < v.z())
    r.fail("plausibility.pose_max_rate_rps: " + std::to_string(p.pose_max_rate_rps) +
           " rad/s is below mpc.max_velocity's rate (" + std::to_string(v.z()) +
           " rad/s): the walker's own turning would be refused as a jump");
}

}  // namespace

WalkerConfig readConfig(const toml::table& root, const std::string& source) {
  ConfigReader r(root, source);
  WalkerConfig c;
  readConfigKeys(r, c);
  resolveConfigPaths(c, source);
  // What spans keys, once every key is read.
  r.crossCheck("robot.", c.robot.validate());
  checkPath(r, c.path);
  r.crossCheck("mpc.", c.mpc.validate());
  checkSim(r, c);
  checkActive(r, c.active, c.loop.rate_hz);
  checkPsrConfig(r, c.psr);
  checkFallConfig(r, c.fall);
  r.crossCheck("trigger.", c.trigger.validate());
  r.crossCheck("caution.", c.caution.validate());
  r.crossCheck("pacing.", c.pacing.validate());
  checkPlausibility(r, c);
  checkHalConfig(r, c.hal);
  // The receiver must never preempt the loop it feeds (docs/daemon.md).
  if (c.hal.udp.receiver_priority > 0 && c.daemon.realtime.fifo_priority > 0 &&
      c.hal.udp.receiver_priority >= c.daemon.realtime.fifo_priority)
    r.fail("hal.udp.receiver_priority: " + std::to_string(c.hal.udp.receiver_priority) +
           " must be below daemon.realtime.fifo_priority (" +
           std::to_string(c.daemon.realtime.fifo_priority) + ")");
  checkWalkersimConfig(r, c.walkersim);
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
