#include "walker/model/robot_model.hpp"

#include <cmath>
#include <stdexcept>

#include <Eigen/LU>

namespace walker::model {

RobotModel::RobotModel(const RobotParams& params) : params_(params) {
  if (auto e = params.validate(); !e.empty()) throw std::invalid_argument("robot: " + e);
  g_ = params.cogBody();
  const double mass = params.robot_mass_kg + params.patient_mass_kg;
  const double inertia =
      params.inertia_kgm2 + params.patient_mass_kg * params.cog_offset_m * params.cog_offset_m;
  m0_ = Vec3(mass, mass, inertia).asDiagonal();
  m0inv_ = Vec3(1.0 / mass, 1.0 / mass, 1.0 / inertia).asDiagonal();
  const double L = params.wheel_distance_m;
  lambda_ << L - g_.x(), L - g_.y(), L + g_.x(), L + g_.y();
}

double RobotModel::p(double theta) const noexcept {
  return -(g_.x() * std::sin(theta) + g_.y() * std::cos(theta));
}

double RobotModel::q(double theta) const noexcept {
  return g_.x() * std::cos(theta) - g_.y() * std::sin(theta);
}

Mat3 RobotModel::K(double theta) const noexcept {
  Mat3 k = Mat3::Identity();
  k(0, 2) = p(theta);
  k(1, 2) = q(theta);
  return k;
}

Mat3 RobotModel::Kinv(double theta) const noexcept {
  // K is unit upper triangular with only the last column filled: its inverse negates it.
  Mat3 k = Mat3::Identity();
  k(0, 2) = -p(theta);
  k(1, 2) = -q(theta);
  return k;
}

Mat34 RobotModel::B(double theta) const noexcept {
  const double s = std::sin(theta);
  const double c = std::cos(theta);
  Mat34 b;
  // clang-format off
  b << -s,          c,           -s,          c,
        c,          s,            c,          s,
        lambda_[0], -lambda_[1], -lambda_[2], lambda_[3];
  // clang-format on
  return b;
}

Mat43 RobotModel::Bpinv(double theta) const noexcept {
  const Mat34 b = B(theta);
  const Mat3 bbt = b * b.transpose();
  // BBᵀ is symmetric positive definite (B has full row rank); the 3×3 closed-form inverse of
  // Eigen is exact enough here and allocation-free.
  return b.transpose() * bbt.inverse();
}

Vec3 RobotModel::velocityFromRimSpeeds(const Vec4& rim, double theta) const noexcept {
  // Bᵀ has full column rank, so (Bᵀ)⁺ = (BBᵀ)⁻¹B = (B⁺)ᵀ solves Bᵀ(Kξ) = r in least squares.
  return Kinv(theta) * (Bpinv(theta).transpose() * rim);
}

Vec4 RobotModel::rimSpeeds(const Vec3& xi, double theta) const noexcept {
  return B(theta).transpose() * (K(theta) * xi);
}

Vec3 RobotModel::centripetal(const Vec3& xi, double theta) const noexcept {
  const double w2 = xi.z() * xi.z();
  return {q(theta) * w2, -p(theta) * w2, 0.0};
}

Vec3 RobotModel::acceleration(const Vec3& xi, const Vec4& u, double theta) const noexcept {
  return Kinv(theta) * (m0inv_ * (B(theta) * u)) + centripetal(xi, theta);
}

Mat3 RobotModel::jacobianXi(const Vec3& xi, double theta) const noexcept {
  Mat3 a = Mat3::Zero();
  a(0, 2) = 2.0 * q(theta) * xi.z();
  a(1, 2) = -2.0 * p(theta) * xi.z();
  return a;
}

Mat34 RobotModel::jacobianU(double theta) const noexcept {
  return Kinv(theta) * m0inv_ * B(theta);
}

Vec4 RobotModel::referenceInput(const Vec3& xi_r, const Vec3& xi_r_dot,
                                double theta) const noexcept {
  return Bpinv(theta) * (m0_ * (K(theta) * (xi_r_dot - centripetal(xi_r, theta))));
}

DiscreteErrorModel RobotModel::discretise(const Vec3& xi_r, double theta, double T) const noexcept {
  return {Mat3::Identity() + T * jacobianXi(xi_r, theta), T * jacobianU(theta)};
}

}  // namespace walker::model
