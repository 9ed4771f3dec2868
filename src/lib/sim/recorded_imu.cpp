#include "walker/sim/recorded_imu.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

namespace walker::sim {

namespace {
std::invalid_argument problem(const std::string& what) {
  return std::invalid_argument("recorded IMU track: " + what);
}
}  // namespace

RecordedImuTrack::RecordedImuTrack(const std::vector<msg::ImuSample>& source, double source_rate_hz,
                                   const Mat3& sensor_from_source, double rate_hz,
                                   double attitude_tau_s)
    : source_rate_hz_(source_rate_hz), rate_hz_(rate_hz) {
  if (source.empty()) throw problem("no samples");
  if (!(std::isfinite(source_rate_hz) && source_rate_hz > 0.0))
    throw problem("source rate must be a finite number > 0 Hz");
  if (!(std::isfinite(rate_hz) && rate_hz > 0.0))
    throw problem("rate_hz must be a finite number > 0 Hz");
  if (!(std::isfinite(attitude_tau_s) && attitude_tau_s > 0.0))
    throw problem("attitude_tau_s must be a finite number > 0 s");
  if (!sensor_from_source.allFinite() ||
      !(sensor_from_source.transpose() * sensor_from_source).isIdentity(1e-9) ||
      sensor_from_source.determinant() < 0.0)
    throw problem("sensor_from_source is not a rotation");
  source_per_sample_ = source_rate_hz / rate_hz;
  const double last = static_cast<double>(source.size() - 1) / source_per_sample_;
  size_ = static_cast<std::int64_t>(std::floor(last + 1e-9)) + 1;

  // Attitude, an estimate of what the IMU's own filter reports (SisFall has no attitude):
  // roll and pitch of the gravity direction, the accelerometer low-passed with a first-order
  // filter (τ = attitude_tau_s) so that gait accelerations do not tilt it; yaw the integral of
  // the sensor's z rate (trapezoidal) — exact only while the sensor's z stays vertical, and,
  // like any gyro-only heading, drifting with the rate bias. Stored unwrapped so that the
  // interpolation never blends across ±π; wrapped on reading.
  const double dt = 1.0 / source_rate_hz;
  const double alpha = dt / (attitude_tau_s + dt);
  rows_.resize(source.size());
  Vec3 gravity = Vec3::Zero();
  double yaw = 0.0;
  Vec3 prev_gyro = Vec3::Zero();
  for (std::size_t i = 0; i < source.size(); ++i) {
    if (!source[i].accel_mps2.allFinite() || !source[i].gyro_rps.allFinite())
      throw problem("sample " + std::to_string(i) + " is not finite");
    const Vec3 a = sensor_from_source * source[i].accel_mps2;
    const Vec3 w = sensor_from_source * source[i].gyro_rps;
    if (i == 0) {
      gravity = a;  // start settled, as a filter that has been running
    } else {
      gravity += alpha * (a - gravity);
      yaw += 0.5 * (prev_gyro.z() + w.z()) * dt;
    }
    prev_gyro = w;
    // Specific force reads +g on z when level: roll = atan2(f_y, f_z), and a nose-down pitch
    // dips x (f_x = −g sin pitch), the convention of ImuModel's eulerZyx.
    const double roll = std::atan2(gravity.y(), gravity.z());
    const double pitch = std::atan2(-gravity.x(), std::hypot(gravity.y(), gravity.z()));
    Row& r = rows_[i];
    for (int k = 0; k < 3; ++k) {
      r[k] = static_cast<float>(a(k));
      r[3 + k] = static_cast<float>(w(k));
    }
    r[6] = static_cast<float>(roll);
    r[7] = static_cast<float>(pitch);
    r[8] = static_cast<float>(yaw);
  }
}

double RecordedImuTrack::durationS() const noexcept {
  return static_cast<double>(rows_.size() - 1) / source_rate_hz_;
}

msg::ImuSample RecordedImuTrack::sample(std::int64_t k) const noexcept {
  msg::ImuSample out;
  out.t_ns = static_cast<std::int64_t>(std::llround(static_cast<double>(k) * 1e9 / rate_hz_));
  const std::int64_t kc = std::clamp<std::int64_t>(k, 0, size_ - 1);
  const double x = static_cast<double>(kc) * source_per_sample_;
  const auto n = static_cast<std::int64_t>(rows_.size());
  const std::int64_t i0 = std::min(static_cast<std::int64_t>(std::floor(x)), n - 1);
  const std::int64_t i1 = std::min(i0 + 1, n - 1);
  const double f = x - static_cast<double>(i0);
  const Row& a = rows_[static_cast<std::size_t>(i0)];
  const Row& b = rows_[static_cast<std::size_t>(i1)];
  auto lerp = [&](int j) {
    return static_cast<double>(a[j]) + f * (static_cast<double>(b[j]) - static_cast<double>(a[j]));
  };
  for (int j = 0; j < 3; ++j) {
    out.accel_mps2(j) = lerp(j);
    out.gyro_rps(j) = lerp(3 + j);
  }
  out.angle_rad = Vec3(lerp(6), lerp(7), std::remainder(lerp(8), 2.0 * std::numbers::pi));
  return out;
}

}  // namespace walker::sim
