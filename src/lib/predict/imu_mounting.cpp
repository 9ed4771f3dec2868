#include "walker/predict/imu_mounting.hpp"

#include <cmath>

#include <Eigen/Geometry>
#include <Eigen/LU>

namespace walker::predict {

std::string AxisMap::parse(const std::array<std::string, 3>& entries) {
  static constexpr const char* kBody[3] = {"x", "y", "z"};
  AxisMap m;
  for (int i = 0; i < 3; ++i) {
    std::string e = entries[i];
    int s = 1;
    if (!e.empty() && (e[0] == '+' || e[0] == '-')) {
      s = e[0] == '-' ? -1 : 1;
      e.erase(0, 1);
    }
    if (e.size() != 1 || e[0] < 'x' || e[0] > 'z')
      return std::string("body ") + kBody[i] + ": \"" + entries[i] +
             "\" is not a sensor axis (x, y, z with an optional sign)";
    m.axis[i] = e[0] - 'x';
    m.sign[i] = s;
  }
  if (m.axis[0] == m.axis[1] || m.axis[0] == m.axis[2] || m.axis[1] == m.axis[2])
    return "each sensor axis must appear once";
  if (m.matrix().determinant() < 0.0)
    return "the map mirrors the sensor (det = -1): flip the sign of one axis";
  *this = m;
  return {};
}

Mat3 AxisMap::matrix() const noexcept {
  Mat3 m = Mat3::Zero();
  for (int i = 0; i < 3; ++i)
    m(i, axis[i]) = sign[i];
  return m;
}

Mat3 bodyFromSensor(const AxisMap& map, const Vec3& rpy) noexcept {
  const Mat3 r =
      (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
       Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
          .toRotationMatrix();
  return r * map.matrix();
}

AxisMap sisfallAxisMap() noexcept {
  AxisMap m;
  m.axis = {2, 0, 1};
  m.sign = {1, -1, -1};
  return m;
}

}  // namespace walker::predict
