#include "walker/sim/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "walker/control/mode.hpp"
#include "walker/predict/psr_velocity_predictor.hpp"

namespace walker::sim {

ClosedLoop::ClosedLoop(SimulatedWalker& walker, control::WheelController& controller,
                       const path::Path& path, double rate_hz, double settle_s)
    : walker_(walker),
      controller_(controller),
      path_(path),
      period_ns_(std::llround(1e9 / rate_hz)),
      settle_s_(settle_s) {
  if (!(rate_hz > 0.0) || period_ns_ % walker.tickNs() != 0)
    throw std::invalid_argument("loop.rate_hz must divide the simulator base rate");
}

RunSummary ClosedLoop::run(double seconds, telemetry::TelemetrySink* sink) {
  RunSummary out;
  out.settle_s = settle_s_;
  out.event = walker_.patient().event();
  const double dt = static_cast<double>(period_ns_) * 1e-9;
  const long cycles = std::lround(seconds / dt);

  msg::RobotPoseSample pose{};
  msg::PatientSpeedSample speed{};
  walker_.takePose(pose);
  walker_.takePatientSpeed(speed);
  controller_.reset(walker_.plant().state().force);
  Vec4 last_command = walker_.plant().state().force;
  Vec3 imu_accel = Vec3::Zero();
  Vec3 imu_gyro = Vec3::Zero();
  Vec3 imu_angle = Vec3::Zero();
  Vec3 imu_gyro_world = Vec3::Zero();

  double sum_pos2 = 0.0;
  Vec3 sum_vel2 = Vec3::Zero();
  long n_err = 0;
  out.completed = true;
  for (long k = 0; k < cycles; ++k) {
    const double t = walker_.nowS();
    walker_.takePose(pose);  // keep the previous sample when none arrived this cycle
    walker_.takePatientSpeed(speed);
    // The fall predictor consumes these samples in a later stage of the loop; the telemetry
    // (and the PSR predictor, SPEC §2 step 4) gets them decimated to the loop rate.
    msg::ImuSample imu{};
    Vec3 accel_sum = Vec3::Zero();
    Vec3 gyro_sum = Vec3::Zero();
    Vec3 gyro_world_sum = Vec3::Zero();
    int imu_count = 0;
    while (walker_.popImu(imu)) {
      accel_sum += imu.accel_mps2;
      gyro_sum += imu.gyro_rps;
      gyro_world_sum += predict::worldAngularRate(imu.gyro_rps, imu.angle_rad);
      imu_angle = imu.angle_rad;
      ++imu_count;
    }
    if (imu_count > 0) {  // else the previous cycle's values are kept (zero-order hold)
      imu_accel = accel_sum / static_cast<double>(imu_count);
      imu_gyro = gyro_sum / static_cast<double>(imu_count);
      imu_gyro_world = gyro_world_sum / static_cast<double>(imu_count);
    }

    control::ControllerInput in;
    in.t_s = t;
    in.dt_s = dt;
    in.pose = pose.pose;
    in.velocity = pose.velocity;
    in.desired = path_.at(t);
    in.patient_velocity = speed.velocity;
    const control::ControllerOutput u = controller_.update(in);
    walker_.command(u.force_n);

    const PlantState& x = walker_.plant().state();
    const PatientState& ps = walker_.patient().state();
    if (u.status != control::ControlStatus::kOk) ++out.invalid_outputs;
    out.max_force_n = std::max(out.max_force_n, u.force_n.cwiseAbs().maxCoeff());
    out.max_force_rate_nps =
        std::max(out.max_force_rate_nps, (u.force_n - last_command).cwiseAbs().maxCoeff() / dt);
    last_command = u.force_n;
    out.max_displacement_m = std::max(out.max_displacement_m, ps.displacement.norm());
    if (t >= settle_s_) {
      const double e = (x.pose.head<2>() - in.desired.pose.head<2>()).norm();
      sum_pos2 += e * e;
      out.max_position_error_m = std::max(out.max_position_error_m, e);
      sum_vel2 += (x.velocity - in.desired.velocity).cwiseAbs2();
      ++n_err;
    }

    if (sink != nullptr) {
      telemetry::TelemetryRecord r;
      r.t_s = t;
      r.mode = static_cast<std::uint8_t>(control::Mode::kTrack);
      r.control_status = static_cast<std::uint8_t>(u.status);
      r.ref_pose = in.desired.pose;
      r.ref_velocity = in.desired.velocity;
      r.pose = x.pose;
      r.velocity = x.velocity;
      r.measured_pose = pose.pose;
      r.measured_velocity = pose.velocity;
      r.force_command = u.force_n;
      r.force_applied = x.force;
      r.patient_position = ps.trunk_position.head<2>();
      r.patient_velocity = walker_.patient().measuredVelocity();
      r.patient_velocity_measured = speed.velocity;
      r.imu_accel = imu_accel;
      r.imu_gyro = imu_gyro;
      r.imu_angle = imu_angle;
      r.imu_gyro_world = imu_gyro_world;
      r.displacement_m = ps.displacement.norm();
      r.patient_speed_limit_mps = ps.speed_limit_mps;
      r.patient_phase = static_cast<std::uint8_t>(ps.phase);
      sink->publish(r);
    }

    if (!walker_.advanceTo(walker_.nowNs() + period_ns_)) {
      out.completed = false;
      out.error = walker_.error();
      break;
    }
    ++out.cycles;
  }
  out.duration_s = static_cast<double>(out.cycles) * dt;
  out.fall = walker_.patient().fall();
  if (n_err > 0) {
    out.rms_position_error_m = std::sqrt(sum_pos2 / static_cast<double>(n_err));
    out.rms_velocity_error = (sum_vel2 / static_cast<double>(n_err)).cwiseSqrt();
  }
  return out;
}

}  // namespace walker::sim
