#pragma once
// Sensor models of the simulated walker: what a consumer MEMS chest IMU, an IR patient-speed
// sensor and a camera pose tracker report, with their noise.
#include <string>

#include "walker/msg/messages.hpp"
#include "walker/sim/patient.hpp"
#include "walker/sim/plant.hpp"
#include "walker/util/rng.hpp"

namespace walker::sim {

/// Defaults are those of an MPU-9250-class part (as inside WitMotion's WT901): noise density
/// 300 µg/√Hz and 0.01 °/s/√Hz, turn-on biases of tens of mg and ~0.5 °/s.
struct ImuNoiseParams {
  double rate_hz = 400.0;
  double accel_density_mps2 = 0.002941995;  // per √Hz: 300 µg (the value walkerd.toml ships)
  double gyro_density_rps = 0.01 * 0.017453292519943295;
  double accel_bias_sigma_mps2 = 0.2;
  double gyro_bias_sigma_rps = 0.5 * 0.017453292519943295;
  double angle_noise_rad = 0.005;  // the IMU's own attitude filter
  std::string validate() const;
};

struct SensorParams {
  ImuNoiseParams imu;
  double camera_rate_hz = 100.0;
  double camera_position_noise_m = 0.001;
  double camera_heading_noise_rad = 0.001;
  double camera_velocity_noise_mps = 0.002;
  double camera_rate_noise_rps = 0.002;
  double ir_rate_hz = 100.0;
  double ir_speed_noise_mps = 0.01;
  double ir_rate_noise_rps = 0.02;
  std::string validate() const;
};

class ImuModel {
 public:
  ImuModel(const ImuNoiseParams& params, util::Rng rng);
  msg::ImuSample sample(std::int64_t t_ns, const PatientState& truth) noexcept;
  const Vec3& accelBias() const noexcept { return accel_bias_; }
  const Vec3& gyroBias() const noexcept { return gyro_bias_; }

 private:
  ImuNoiseParams params_;
  util::Rng rng_;
  Vec3 accel_bias_;
  Vec3 gyro_bias_;
  double accel_sigma_;
  double gyro_sigma_;
};

/// Roll, pitch, yaw (ZYX) of a body→world rotation.
Vec3 eulerZyx(const Eigen::Matrix3d& r) noexcept;

}  // namespace walker::sim
