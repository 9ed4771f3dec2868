#include "walker/predict/psr_velocity_predictor.hpp"

#include <Eigen/Geometry>

namespace walker::predict {

Vec3 worldAngularRate(const Vec3& gyro_body, const Vec3& roll_pitch_yaw) noexcept {
  const Vec3& rpy = roll_pitch_yaw;
  const Eigen::Matrix3d r =
      (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
       Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
          .toRotationMatrix();
  return r * gyro_body;
}

}  // namespace walker::predict
