#include "controller_harness.hpp"

#include <algorithm>
#include <cmath>

namespace walker::test {

sim::RunSummary runController(sim::SimulatedWalker& walker, control::WheelController& controller,
                              const path::Path& path, double rate_hz, double seconds,
                              double settle_s,
                              const std::function<void(const HarnessCycle&)>& each) {
  sim::RunSummary out;
  out.settle_s = settle_s;
  out.event = walker.patient().event();
  const auto period_ns = std::llround(1e9 / rate_hz);
  const double dt = static_cast<double>(period_ns) * 1e-9;
  msg::RobotPoseSample pose{};
  msg::PatientSpeedSample speed{};
  walker.takePose(pose);
  walker.takePatientSpeed(speed);
  controller.reset(walker.plant().state().force);
  Vec4 last = walker.plant().state().force;
  double sum_pos2 = 0.0;
  Vec3 sum_vel2 = Vec3::Zero();
  out.completed = true;
  for (long k = 0; k < std::lround(seconds / dt); ++k) {
    const double t = walker.nowS();
    walker.takePose(pose);  // the previous sample is kept when none arrived
    walker.takePatientSpeed(speed);
    control::ControllerInput in;
    in.t_s = t;
    in.dt_s = dt;
    in.pose = pose.pose;
    in.velocity = pose.velocity;
    in.desired = path.at(t);
    in.patient_velocity = speed.velocity;
    const control::ControllerOutput u = controller.update(in);
    walker.command(u.force_n);
    if (each) each({in, u, walker});

    const sim::PlantState& x = walker.plant().state();
    if (u.status != control::ControlStatus::kOk) ++out.invalid_outputs;
    out.max_force_n = std::max(out.max_force_n, u.force_n.cwiseAbs().maxCoeff());
    out.max_force_rate_nps =
        std::max(out.max_force_rate_nps, (u.force_n - last).cwiseAbs().maxCoeff() / dt);
    last = u.force_n;
    out.max_displacement_m =
        std::max(out.max_displacement_m, walker.patient().state().displacement.norm());
    if (t >= settle_s) {
      const double e = (x.pose.head<2>() - in.desired.pose.head<2>()).norm();
      sum_pos2 += e * e;
      out.max_position_error_m = std::max(out.max_position_error_m, e);
      sum_vel2 += (x.velocity - in.desired.velocity).cwiseAbs2();
      ++out.tracking_cycles;
    }
    if (!walker.advanceTo(walker.nowNs() + period_ns)) {
      out.completed = false;
      out.error = walker.error();
      break;
    }
    ++out.cycles;
  }
  out.duration_s = static_cast<double>(out.cycles) * dt;
  out.fall = walker.patient().fall();
  if (out.tracking_cycles > 0) {
    const auto n = static_cast<double>(out.tracking_cycles);
    out.rms_position_error_m = std::sqrt(sum_pos2 / n);
    out.rms_velocity_error = (sum_vel2 / n).cwiseSqrt();
  }
  return out;
}

}  // namespace walker::test
