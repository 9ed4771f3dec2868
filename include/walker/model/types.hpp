#pragma once
// Fixed-size Eigen types of the walker's kinematics: 3 generalised coordinates (x, y, θ) and
// 4 wheel forces. Everything on the real-time path uses these; no dynamic sizes.
#include <Eigen/Core>

namespace walker {

using Vec1 = Eigen::Matrix<double, 1, 1>;
using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat3 = Eigen::Matrix3d;
using Mat34 = Eigen::Matrix<double, 3, 4>;
using Mat43 = Eigen::Matrix<double, 4, 3>;

inline constexpr int kDof = 3;     // x, y, θ
inline constexpr int kWheels = 4;  // f1..f4

}  // namespace walker
