#pragma once
// The typed messages that flow through one control cycle (SPEC §2), PX4-style: drivers and the
// simulator produce them, the pure stages consume them. Plain structs, fixed size, SI units,
// time stamps in nanoseconds of the monotonic clock of whoever received them.
#include <cstdint>

#include "walker/model/types.hpp"

namespace walker::msg {

/// One chest-IMU sample in the body frame: x forward, y left, z up.
struct ImuSample {
  std::int64_t t_ns = 0;
  Vec3 accel_mps2 = Vec3::Zero();  // specific force (gravity included: +9.81 on z at rest)
  Vec3 gyro_rps = Vec3::Zero();    // angular rate
  Vec3 angle_rad = Vec3::Zero();   // roll, pitch, yaw from the IMU's own attitude filter
};

/// Patient velocity as the IR sensor measures it, world frame: vx, vy (m/s), ω (rad/s).
struct PatientSpeedSample {
  std::int64_t t_ns = 0;
  Vec3 velocity = Vec3::Zero();
};

/// Robot pose and velocity from the camera, world frame: x, y (m), θ (rad) and their rates.
struct RobotPoseSample {
  std::int64_t t_ns = 0;
  Vec3 pose = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
};

/// Four wheel forces (N) commanded to the drives.
struct WheelCommand {
  std::int64_t t_ns = 0;
  Vec4 force_n = Vec4::Zero();
};

}  // namespace walker::msg
