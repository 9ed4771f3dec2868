#include "walker/app/hal_loop.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "walker/control/mode.hpp"

namespace walker::app {

HalLoop::HalLoop(const HalLoopDevices& devices, double rate_hz,
                 control::WheelController* controller, const path::Path* path)
    : d_(devices), period_ns_(std::llround(1e9 / rate_hz)), controller_(controller), path_(path) {
  if (!(rate_hz > 0.0)) throw std::invalid_argument("loop rate must be > 0");
  if (controller_ != nullptr && path_ == nullptr)
    throw std::invalid_argument("a controller needs a path to track");
}

HalLoopStats HalLoop::run(double seconds, const HalLoopObserver& observer) {
  HalLoopStats s;
  const double dt = static_cast<double>(period_ns_) * 1e-9;
  const long cycles = std::lround(seconds / dt);
  const std::int64_t start = d_.clock.nowNs();
  msg::PatientSpeedSample speed{};
  msg::RobotPoseSample pose{};
  bool have_pose = false;
  std::int64_t last_imu_ns = 0;
  double sum_e2 = 0.0;
  if (controller_ != nullptr) controller_->reset(Vec4::Zero());

  for (long k = 0; k < cycles; ++k) {
    const std::int64_t deadline = start + k * period_ns_;
    d_.clock.sleepUntil(deadline);
    const std::int64_t lateness = d_.clock.nowNs() - deadline;
    s.max_lateness_ns = std::max(s.max_lateness_ns, lateness);
    if (lateness > period_ns_) ++s.late_cycles;

    // 1. IMU: everything since the last cycle (~4 samples at 400 Hz / 100 Hz).
    const std::size_t n = d_.imu.read(imu_);
    for (std::size_t i = 0; i < n; ++i) {
      if (imu_[i].t_ns < last_imu_ns) ++s.imu_out_of_order;
      last_imu_ns = imu_[i].t_ns;
    }
    s.imu_samples += n;
    s.max_imu_per_cycle = std::max(s.max_imu_per_cycle, static_cast<int>(n));
    // 2. UDP: the newest patient speed and robot pose.
    const hal::SpeedUpdate u = d_.speed.read(speed, pose);
    s.speed_updates += u.patient_speed ? 1 : 0;
    s.pose_updates += u.robot_pose ? 1 : 0;
    have_pose = have_pose || u.robot_pose;
    // 3. CAN: drive feedback, status, faults.
    s.drive_frames += static_cast<std::uint64_t>(std::max(0, d_.drives.drain()));

    // 6. (controller) and 7. CAN: force command + heartbeat.
    Vec4 force = Vec4::Zero();
    bool enable = false;
    if (controller_ != nullptr && have_pose) {
      const double t = static_cast<double>(deadline - start) * 1e-9;
      control::ControllerInput in;
      in.t_s = t;
      in.dt_s = dt;
      in.pose = pose.pose;
      in.velocity = pose.velocity;
      in.desired = path_->at(t);
      in.patient_velocity = speed.velocity;
      force = controller_->update(in).force_n;
      enable = true;
      if (t >= s.settle_s) {
        const double e = (pose.pose.head<2>() - in.desired.pose.head<2>()).norm();
        sum_e2 += e * e;
        ++s.error_samples;
      }
    }
    const auto mode = enable ? control::Mode::kTrack : control::Mode::kIdle;
    if (d_.drives.write(force, static_cast<std::uint8_t>(mode), enable) != hal::IoStatus::kOk)
      ++s.write_failures;
    d_.drives.bus().service(d_.clock.nowNs());
    if (observer) observer(std::span<const msg::ImuSample>(imu_).first(n));
    ++s.cycles;
  }
  if (s.error_samples > 0)
    s.rms_position_error_m = std::sqrt(sum_e2 / static_cast<double>(s.error_samples));
  return s;
}

}  // namespace walker::app
