// The configuration table, part 1: the controller's model of the walker, the loop, the
// prescribed path and the wheel controllers.
#include "config_table_builder.hpp"

namespace walker::app::table {

namespace {

void robotKeys(Builder& b) {
  using P = model::RobotParams;
  b.section("robot",
            "Robot + patient as the controller's model sees them (SPEC §3; paper 001 §4).");
  auto r = b.keysOf([](auto& c) -> auto& { return c.robot; });
  r.key("robot_mass_kg", &P::robot_mass_kg).positive().unit("kg").doc("M");
  r.key("patient_mass_kg", &P::patient_mass_kg).positive().unit("kg").doc("m");
  r.key("wheel_distance_m", &P::wheel_distance_m)
      .positive()
      .unit("m")
      .doc("L, centre to each wheel");
  r.key("inertia_kgm2", &P::inertia_kgm2).positive().unit("kg m^2").doc("I0");
  r.key("cog_offset_m", &P::cog_offset_m)
      .nonNegative()
      .unit("m")
      .doc("r0: COG of robot + patient from the centre (< wheel_distance_m)");
  r.key("cog_direction_rad", &P::cog_direction_rad)
      .unit("rad")
      .doc("beta: direction of the COG offset, body frame");

  using L = control::ForceLimits;
  b.section("limits", "Wheel force limits every controller honours.");
  auto l = b.keysOf([](auto& c) -> auto& { return c.limits; });
  l.key("max_force_n", &L::max_force_n).positive().unit("N").doc("|f| of each wheel");
  l.key("max_rate_nps", &L::max_rate_nps).positive().unit("N/s").doc("|df/dt| of each wheel");
}

void loopKeys(Builder& b) {
  b.section("loop");
  auto l = b.keysOf([](auto& c) -> auto& { return c.loop; });
  l.key("rate_hz", &LoopConfig::rate_hz)
      .closed(50.0, 1000.0)
      .unit("Hz")
      .doc("control rate; an integer that divides sim.base_rate_hz");
  l.key("overrun_streak", &LoopConfig::overrun_streak)
      .closed(1, 1000)
      .reloadable()
      .doc("consecutive deadline overruns that stop the walker (SAFE_STOP)");
}

void pathKeys(Builder& b) {
  using P = PathConfig;
  b.section("path", "Prescribed path (SPEC §6).");
  auto p = b.keysOf([](auto& c) -> auto& { return c.path; });
  p.key("kind", &P::kind)
      .oneOf({"ellipse", "line", "polyline", "csv", "training"})
      .doc("which of the [path.*] tables below");
  p.key("speed_mps", &P::speed_mps).positive().unit("m/s").doc("line and polyline walking speed");

  b.section("path.ellipse", {}, "paper 000 eq. 35: x = 20 cos(t/10s pace), y = 10 sin(t/10s pace)");
  auto e = b.keysOf([](auto& c) -> auto& { return c.path; });
  e.key("semi_x_m", &P::semi_x_m).positive().unit("m");
  e.key("semi_y_m", &P::semi_y_m).positive().unit("m");
  e.key("pace", &P::pace)
      .positive()
      .doc("1 = the paper (up to 2 m/s); 4 = an elderly patient's <= 0.5 m/s");
  e.key("heading_rad", &P::heading_rad).unit("rad").doc("constant heading (of the line too)");
  e.key("centre_m", &P::centre_m).unit("m");

  b.section("path.line");
  auto l = b.keysOf([](auto& c) -> auto& { return c.path; });
  l.key("start_m", &P::start_m).unit("m");
  l.key("direction_rad", &P::direction_rad).unit("rad");
  l.key("length_m", &P::length_m).positive().unit("m");
  l.alias("heading_rad", &P::heading_rad, "path.ellipse.heading_rad");

  b.section("path.polyline");
  b.keysOf([](auto& c) -> auto& { return c.path; })
      .key("waypoints", &P::waypoints)
      .unit("m, m, rad")
      .doc("[[x, y, theta], ...] walked at path.speed_mps; at least 2 for kind \"polyline\"");

  b.section("path.csv");
  b.keysOf([](auto& c) -> auto& { return c.path; })
      .key("file", &P::file)
      .path()
      .doc("columns t_s, x_m, y_m, theta_rad; required for kind \"csv\"");

  b.section("path.training", {}, "paper 001 §4: x_d = start + v (t + (exp(-rate t) - 1)/rate)");
  auto t = b.keysOf([](auto& c) -> auto& { return c.path; });
  t.key("start_m", &P::training_start_m).unit("m");
  t.key("final_velocity_mps", &P::training_velocity_mps).unit("m/s");
  t.key("rate_per_s", &P::training_rate_per_s).positive().unit("1/s");
  t.key("heading_rad", &P::training_heading_rad).unit("rad");
}

void controllerKeys(Builder& b) {
  using G = control::TrackingGains;
  b.section("controller.tracking",
            "Tracking-only controller (the paper's comparison controller [29]).");
  auto g = b.keysOf([](auto& c) -> auto& { return c.tracking; });
  g.key("kp", &G::kp).nonNegative().unit("1/s").doc("position error -> velocity reference");
  g.key("kv", &G::kv).positive().unit("1/s").doc("velocity error -> acceleration");

  using M = control::MpcParams;
  b.section("mpc",
            "Velocity-tracking MPC (paper 000 §2.3, SPEC §6; controller \"mpc\"). Decision "
            "vector [du(k) .. du(k+Nc-1); eps]: 4*Nc + 1 variables, 4*Nc + 6*Np constraint rows.");
  auto m = b.keysOf([](auto& c) -> auto& { return c.mpc; });
  m.key("prediction_horizon", &M::prediction_horizon)
      .closed(1, control::kMpcMaxPredictionHorizon)
      .unit("loop periods")
      .doc("Np; 30 = 0.3 s at 100 Hz, the paper's window");
  m.key("control_horizon", &M::control_horizon)
      .closed(1, control::kMpcMaxControlHorizon)
      .unit("loop periods")
      .doc("Nc (<= Np); du = 0 afterwards");
  m.key("velocity_weight", &M::velocity_weight)
      .positive()
      .doc("D on the velocity error: (m/s)^-2, (rad/s)^-2");
  m.key("force_rate_weight", &M::force_rate_weight)
      .positive()
      .unit("N^-2")
      .doc("R on each wheel's force step");
  m.key("slack_weight", &M::slack_weight)
      .positive()
      .doc(
          "rho on the speed-limit slack eps: 1e9 keeps eps < 1 % of v_max when the path asks "
          "twice the limit (1e7: 27 %, 1e8: 4 %)");
  m.key("max_slack", &M::max_slack)
      .nonNegative()
      .unit("m/s, rad/s")
      .doc("eps_max: how far the speed limit may be softened");
  m.key("max_velocity", &M::max_velocity)
      .positive()
      .unit("m/s, m/s, rad/s")
      .doc("v_max (the \"paper\" scenario raises it)");
  m.key("kp", &M::kp)
      .nonNegative()
      .unit("1/s")
      .doc("position error -> velocity reference (TRACK mode)");
  m.key("max_iterations", &M::max_iterations)
      .closed(1, 100000)
      .doc("QP working-set changes per cycle; more = solver failure");
  m.key("warm_start", &M::warm_start)
      .doc("start each QP from the previous working set, shifted one step");

  b.section("control", "The daemon's choice of controller for each mode (SPEC §8).");
  b.keysOf([](auto& c) -> auto& { return c.control; })
      .key("track_controller", &ControlConfig::track_controller)
      .oneOf({"mpc", "tracking"})
      .doc("TRACK mode's wheel controller");
}

}  // namespace

void addModelKeys(Builder& b) {
  robotKeys(b);
  loopKeys(b);
  pathKeys(b);
  controllerKeys(b);
}

}  // namespace walker::app::table
