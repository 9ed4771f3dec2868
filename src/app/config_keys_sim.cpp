// The configuration table, part 2: the in-process simulated walker (plant, patient, speed
// incoordination, sensors).
#include <numbers>

#include "config_table_builder.hpp"

namespace walker::app::table {

namespace {

void simKeys(Builder& b) {
  using S = sim::SimParams;
  b.section(
      "sim",
      kRule + "\nIn-process simulated walker (walkerctl scenario, walkerd --sim, walkersim).");
  auto s = b.keysOf([](auto& c) -> auto& { return c.sim; });
  s.key("seed", &S::seed).doc("every random draw of a run follows from it");
  s.key("base_rate_hz", &S::base_rate_hz)
      .closed(100, 100000)
      .unit("Hz")
      .doc("plant RK4 step; divides 1e9, and sensor and loop rates divide it");
  auto initial = b.keysOf([](auto& c) -> auto& { return c.sim.initial; });
  initial.key("initial_pose", &sim::PlantState::pose).unit("m, m, rad");
  initial.key("initial_velocity", &sim::PlantState::velocity)
      .unit("m/s, m/s, rad/s")
      .doc("the path's velocity at t = 0 at pace 4 (paper: [0, 1, 0] at pace 1)");
  s.key("randomize_cog", &S::randomize_cog)
      .doc("draw the true r0 in [cog_offset_min_m, cog_offset_max_m]");
  s.key("cog_offset_min_m", &S::cog_offset_min_m).nonNegative().unit("m");
  s.key("cog_offset_max_m", &S::cog_offset_max_m)
      .nonNegative()
      .unit("m")
      .doc("(>= cog_offset_min_m, < robot.wheel_distance_m)");
  s.key("randomize_cadence", &S::randomize_cadence)
      .doc("draw the patient's step frequency in [1.8, 2.0] Hz");
  s.key("randomize_patient", &S::randomize_patient)
      .doc(
          "draw the patient's mass in [45, 90] kg, the sensor noise x [0.5, 2] and the wheel "
          "friction in [1, 4] N s/m");
}

void plantKeys(Builder& b) {
  b.section("sim.plant",
            "How the true plant differs from [robot] (the controller never sees its own model).");
  using M = MismatchConfig;
  auto m = b.keysOf([](auto& c) -> auto& { return c.mismatch; });
  m.key("mass_scale", &M::mass_scale).closed(0.1, 10.0).doc("robot and patient mass");
  m.key("inertia_scale", &M::inertia_scale).closed(0.1, 10.0);
  m.key("cog_offset_scale", &M::cog_offset_scale).closed(0.0, 10.0).doc("r0");
  m.key("cog_direction_offset_rad", &M::cog_direction_offset_rad).unit("rad");
  using P = sim::PlantParams;
  auto p = b.keysOf([](auto& c) -> auto& { return c.sim.plant; });
  p.key("friction_ns_per_m", &P::friction_ns_per_m)
      .nonNegative()
      .unit("N s/m")
      .doc("viscous friction of each wheel along its drive axis");
  p.key("force_limit_n", &P::force_limit_n).positive().unit("N").doc("what the drives can deliver");
  p.key("force_rate_limit_nps", &P::force_rate_limit_nps).positive().unit("N/s");
}

void patientKeys(Builder& b) {
  using P = sim::PatientParams;
  b.section("sim.patient");
  auto p = b.keysOf([](auto& c) -> auto& { return c.sim.patient; });
  p.key("support_point_body_m", &P::support_point_body)
      .unit("m")
      .doc("where the patient stands in the walker frame");
  p.key("support_radius_m", &P::support_radius_m)
      .positive()
      .unit("m")
      .doc("leaving it for longer than recovery_time_s is a fall");
  p.key("recovery_time_s", &P::recovery_time_s).positive().unit("s");
  p.key("max_speed_mps", &P::max_speed_mps).positive().unit("m/s");
  p.key("max_accel_mps2", &P::max_accel_mps2).positive().unit("m/s^2");
  p.key("follow_gain_per_s", &P::follow_gain_per_s)
      .positive()
      .unit("1/s")
      .doc("position correction towards the support point");
  p.key("response_time_s", &P::response_time_s)
      .positive()
      .unit("s")
      .doc("lag of the walking speed behind the intended one");
  p.key("yaw_gain_per_s", &P::yaw_gain_per_s)
      .positive()
      .unit("1/s")
      .doc("trunk yaw follows the walker heading");
  p.key("lean_rad", &P::lean_rad).unit("rad").doc("nominal forward trunk lean");
  p.key("lean_per_m", &P::lean_per_m)
      .nonNegative()
      .unit("rad/m")
      .doc("tilt towards the walker per metre of lag");
  p.key("chest_height_m", &P::chest_height_m)
      .positive()
      .unit("m")
      .doc("feet to chest IMU: the fall pendulum's length");
  p.key("impact_angle_rad", &P::impact_angle_rad)
      .leftOpen(0.0, std::numbers::pi / 2.0)
      .unit("rad")
      .doc("trunk tilt at which the chest hits the ground");
  p.key("leading", &P::leading).doc("active training: the patient walks the path by himself");
  p.key("lead_pace", &P::lead_pace)
      .positive()
      .doc("leading: at this fraction of the path's timing (0.8 = 20 % slower)");

  using G = sim::GaitParams;
  b.section("sim.patient.gait");
  auto g = b.keysOf([](auto& c) -> auto& { return c.sim.patient.gait; });
  g.key("step_frequency_hz", &G::step_frequency_hz)
      .positive()
      .unit("Hz")
      .doc("cadence at full speed (unless sim.randomize_cadence)");
  g.key("speed_oscillation", &G::speed_oscillation)
      .closed(0.0, 1.0)
      .doc("forward speed modulation, fraction of the walking speed");
  g.key("lateral_sway_m", &G::lateral_sway_m).nonNegative().unit("m");
  g.key("vertical_bounce_m", &G::vertical_bounce_m).nonNegative().unit("m");
  g.key("pitch_oscillation_rad", &G::pitch_oscillation_rad).nonNegative().unit("rad");
  g.key("roll_oscillation_rad", &G::roll_oscillation_rad).nonNegative().unit("rad");
  g.key("yaw_oscillation_rad", &G::yaw_oscillation_rad).nonNegative().unit("rad");
  g.key("full_speed_mps", &G::full_speed_mps)
      .positive()
      .unit("m/s")
      .doc("below it the gait amplitudes shrink to zero");
}

void incoordinationKeys(Builder& b) {
  using I = sim::IncoordinationParams;
  b.section("sim.incoordination",
            "Speed incoordination (paper 000 §3.3); the \"fall\" scenario enables it.");
  auto i = b.keysOf([](auto& c) -> auto& { return c.sim.incoordination; });
  i.key("enabled", &I::enabled);
  i.key("earliest_s", &I::earliest_s)
      .closed(0.0, 1e6)
      .unit("s")
      .doc("onset drawn uniformly in [earliest_s, latest_s]");
  i.key("latest_s", &I::latest_s).closed(0.0, 1e6).unit("s");
  i.key("stumble_probability", &I::stumble_probability).closed(0.0, 1.0).doc("else fatigue");
  i.key("fatigue_fraction_min", &I::fatigue_fraction_min)
      .closed(0.0, 1.0)
      .doc("fatigue: the speed falls to this fraction of the onset speed ...");
  i.key("fatigue_fraction_max", &I::fatigue_fraction_max).closed(0.0, 1.0);
  i.key("fatigue_ramp_min_s", &I::fatigue_ramp_min_s)
      .closed(0.01, 60.0)
      .unit("s")
      .doc("... within this long, for the rest of the session");
  i.key("fatigue_ramp_max_s", &I::fatigue_ramp_max_s).closed(0.01, 60.0).unit("s");
  i.key("stumble_fraction", &I::stumble_fraction)
      .closed(0.0, 1.0)
      .doc("stumble: the speed drops to this fraction ...");
  i.key("stumble_min_s", &I::stumble_min_s)
      .closed(0.01, 10.0)
      .unit("s")
      .doc("... for this long, then recovers");
  i.key("stumble_max_s", &I::stumble_max_s).closed(0.01, 10.0).unit("s");
  i.key("stumble_recovery_s", &I::stumble_recovery_s).closed(0.01, 60.0).unit("s");
}

void sensorKeys(Builder& b) {
  using S = sim::SensorParams;
  b.section("sim.sensors");
  auto s = b.keysOf([](auto& c) -> auto& { return c.sim.sensors; });
  s.key("camera_rate_hz", &S::camera_rate_hz).positive().unit("Hz").doc("divides sim.base_rate_hz");
  s.key("camera_position_noise_m", &S::camera_position_noise_m).nonNegative().unit("m");
  s.key("camera_heading_noise_rad", &S::camera_heading_noise_rad).nonNegative().unit("rad");
  s.key("camera_velocity_noise_mps", &S::camera_velocity_noise_mps).nonNegative().unit("m/s");
  s.key("camera_rate_noise_rps", &S::camera_rate_noise_rps).nonNegative().unit("rad/s");
  s.key("ir_rate_hz", &S::ir_rate_hz).positive().unit("Hz").doc("divides sim.base_rate_hz");
  s.key("ir_speed_noise_mps", &S::ir_speed_noise_mps).nonNegative().unit("m/s");
  s.key("ir_rate_noise_rps", &S::ir_rate_noise_rps).nonNegative().unit("rad/s");

  using I = sim::ImuNoiseParams;
  b.section("sim.sensors.imu", {},
            "MPU-9250 class (WitMotion WT901): 300 ug/sqrt(Hz), 0.01 dps/sqrt(Hz)");
  auto i = b.keysOf([](auto& c) -> auto& { return c.sim.sensors.imu; });
  i.key("rate_hz", &I::rate_hz).positive().unit("Hz").doc("divides sim.base_rate_hz");
  i.key("accel_density_mps2", &I::accel_density_mps2).nonNegative().unit("m/s^2/sqrt(Hz)");
  i.key("gyro_density_rps", &I::gyro_density_rps).nonNegative().unit("rad/s/sqrt(Hz)");
  i.key("accel_bias_sigma_mps2", &I::accel_bias_sigma_mps2).nonNegative().unit("m/s^2");
  i.key("gyro_bias_sigma_rps", &I::gyro_bias_sigma_rps).nonNegative().unit("rad/s");
  i.key("angle_noise_rad", &I::angle_noise_rad)
      .nonNegative()
      .unit("rad")
      .doc("the IMU's own attitude filter");
}

void playbackKeys(Builder& b) {
  using P = SimPlaybackConfig;
  b.section("sim.playback",
            "walkerd --sim only: one SisFall trial as the chest IMU, after the subject's own "
            "walking (docs/simulator.md, \"Recorded patients\"); everything else simulated. "
            "make sim-recordings uses it to make recordings from real falls.");
  auto p = b.keysOf([](auto& c) -> auto& { return c.playback; });
  p.key("data", &P::data).path().doc("the SisFall folder (\"\" = the synthetic IMU)");
  p.key("subject", &P::subject).doc("e.g. \"SA04\" (any SisFall subject)");
  p.key("activity", &P::activity).doc("e.g. \"F01\" (a fall) or \"D07\" (an activity)");
  p.key("trial", &P::trial).closed(1, 99).doc("its trial number (R01 = 1)");
  p.key("walk_s", &P::walk_s).closed(1.0, 600.0).unit("s").doc("the walking played before it");
}

}  // namespace

void addSimKeys(Builder& b) {
  simKeys(b);
  plantKeys(b);
  patientKeys(b);
  incoordinationKeys(b);
  sensorKeys(b);
  playbackKeys(b);
}

}  // namespace walker::app::table
