#include "walker/sim/sensors.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace walker::sim {

namespace {
constexpr double kGravity = 9.80665;

Vec3 gaussian(util::Rng& rng, double sigma) noexcept {
  const double x = rng.normal();
  const double y = rng.normal();
  const double z = rng.normal();
  return sigma * Vec3(x, y, z);
}

void nonNegative(std::ostringstream& s, const char* name, double v) {
  if (s.str().empty() && !(std::isfinite(v) && v >= 0.0))
    s << name << " must be a finite number >= 0, got " << v;
}
void positive(std::ostringstream& s, const char* name, double v) {
  if (s.str().empty() && !(std::isfinite(v) && v > 0.0))
    s << name << " must be a finite number > 0, got " << v;
}
}  // namespace

std::string ImuNoiseParams::validate() const {
  std::ostringstream s;
  positive(s, "rate_hz", rate_hz);
  nonNegative(s, "accel_density_mps2", accel_density_mps2);
  nonNegative(s, "gyro_density_rps", gyro_density_rps);
  nonNegative(s, "accel_bias_sigma_mps2", accel_bias_sigma_mps2);
  nonNegative(s, "gyro_bias_sigma_rps", gyro_bias_sigma_rps);
  nonNegative(s, "angle_noise_rad", angle_noise_rad);
  return s.str();
}

std::string SensorParams::validate() const {
  if (auto e = imu.validate(); !e.empty()) return "imu." + e;
  std::ostringstream s;
  positive(s, "camera_rate_hz", camera_rate_hz);
  positive(s, "ir_rate_hz", ir_rate_hz);
  nonNegative(s, "camera_position_noise_m", camera_position_noise_m);
  nonNegative(s, "camera_heading_noise_rad", camera_heading_noise_rad);
  nonNegative(s, "camera_velocity_noise_mps", camera_velocity_noise_mps);
  nonNegative(s, "camera_rate_noise_rps", camera_rate_noise_rps);
  nonNegative(s, "ir_speed_noise_mps", ir_speed_noise_mps);
  nonNegative(s, "ir_rate_noise_rps", ir_rate_noise_rps);
  return s.str();
}

ImuModel::ImuModel(const ImuNoiseParams& params, util::Rng rng)
    : params_(params),
      rng_(rng),
      accel_bias_(gaussian(rng_, params.accel_bias_sigma_mps2)),
      gyro_bias_(gaussian(rng_, params.gyro_bias_sigma_rps)),
      // White noise of density ρ sampled at f_s with an anti-alias bandwidth of f_s / 2.
      accel_sigma_(params.accel_density_mps2 * std::sqrt(params.rate_hz / 2.0)),
      gyro_sigma_(params.gyro_density_rps * std::sqrt(params.rate_hz / 2.0)) {}

msg::ImuSample ImuModel::sample(std::int64_t t_ns, const PatientState& truth) noexcept {
  msg::ImuSample out;
  out.t_ns = t_ns;
  // An accelerometer measures specific force: R ᵀ (a − g), with g = (0, 0, −9.81) in the world.
  const Vec3 specific = truth.trunk_acceleration + Vec3(0.0, 0.0, kGravity);
  out.accel_mps2 =
      truth.trunk_rotation.transpose() * specific + accel_bias_ + gaussian(rng_, accel_sigma_);
  out.gyro_rps = truth.trunk_rate_body + gyro_bias_ + gaussian(rng_, gyro_sigma_);
  out.angle_rad = eulerZyx(truth.trunk_rotation) + gaussian(rng_, params_.angle_noise_rad);
  return out;
}

Vec3 eulerZyx(const Eigen::Matrix3d& r) noexcept {
  const double pitch = -std::asin(std::clamp(r(2, 0), -1.0, 1.0));
  return {std::atan2(r(2, 1), r(2, 2)), pitch, std::atan2(r(1, 0), r(0, 0))};
}

}  // namespace walker::sim
