#pragma once
// Dynamics of the omnidirectional walker (SPEC §3; paper 000 eq. 11, 19–26).
//
//   M₀ K(θ) Ẍ + M₀ K̇(θ) Ẋ = B(θ) U                                   (eq. 11)
//   ξ = Ẋ,  ξ̇ = f(ξ, u; θ) = K⁻¹ M₀⁻¹ B u + c(ξ, θ)                     (eq. 19–20)
//   c = [q θ̇², −p θ̇², 0]ᵀ   (from −K⁻¹ K̇ ξ with ṗ = −q θ̇, q̇ = p θ̇)
//
// X = [x, y, θ] is the geometric centre in the world frame; K(θ)Ẋ is the COG velocity. Wheel i
// sits at L·(cos((i−1)π/2), sin((i−1)π/2)) in the body frame; wheels 1, 3 push along body y,
// wheels 2, 4 along body x. All members are allocation-free and usable on the real-time path.
#include "walker/model/robot_params.hpp"
#include "walker/model/types.hpp"

namespace walker::model {

/// Forward-Euler discretisation of the linear error model about a reference (eq. 25–26):
/// ξ̃(k+1) = Ã ξ̃(k) + B̃ ũ(k), Ã = I + T Ā, B̃ = T B̄.
struct DiscreteErrorModel {
  Mat3 A;
  Mat34 B;
};

class RobotModel {
 public:
  /// Throws std::invalid_argument naming the field when `params` is not physical.
  explicit RobotModel(const RobotParams& params);

  const RobotParams& params() const noexcept { return params_; }

  /// M₀ = diag(M + m, M + m, I₀ + m r₀²).
  const Mat3& massMatrix() const noexcept { return m0_; }
  /// λ₁ = L − g_x, λ₂ = L − g_y, λ₃ = L + g_x, λ₄ = L + g_y: moment arms about the COG.
  const Vec4& momentArms() const noexcept { return lambda_; }

  /// p = −(g_x sinθ + g_y cosθ).
  double p(double theta) const noexcept;
  /// q = g_x cosθ − g_y sinθ.
  double q(double theta) const noexcept;
  /// K(θ) = [[1,0,p],[0,1,q],[0,0,1]] maps Ẋ to the COG velocity.
  Mat3 K(double theta) const noexcept;
  Mat3 Kinv(double theta) const noexcept;
  /// B(θ): columns (−sinθ, cosθ, λ₁), (cosθ, sinθ, −λ₂), (−sinθ, cosθ, −λ₃), (cosθ, sinθ, λ₄).
  Mat34 B(double theta) const noexcept;
  /// Minimum-norm right inverse B⁺ = Bᵀ(BBᵀ)⁻¹ (B has full row rank for any θ since L > 0).
  Mat43 Bpinv(double theta) const noexcept;

  /// ξ from the drives' rim speeds r = Bᵀ(θ) K(θ) ξ (wheel odometry): the least-squares
  /// ξ = K⁻¹ (B⁺)ᵀ r of the four rim speeds, exact when they are consistent.
  Vec3 velocityFromRimSpeeds(const Vec4& rim, double theta) const noexcept;
  /// The rim speeds r = Bᵀ(θ) K(θ) ξ a body velocity ξ implies (each wheel along its drive
  /// axis): what the drives report when the wheels roll without slipping.
  Vec4 rimSpeeds(const Vec3& xi, double theta) const noexcept;

  /// c(ξ, θ) = [q θ̇², −p θ̇², 0]ᵀ, the centripetal term of the COG offset.
  Vec3 centripetal(const Vec3& xi, double theta) const noexcept;
  /// ξ̇ = f(ξ, u; θ) (eq. 20).
  Vec3 acceleration(const Vec3& xi, const Vec4& u, double theta) const noexcept;

  /// Ā = ∂f/∂ξ = [[0,0,2qθ̇],[0,0,−2pθ̇],[0,0,0]]. The paper's eq. 24 writes −ṗ, −q̇, which is
  /// half of the exact derivative of c; SPEC §6 asks for the exact one.
  Mat3 jacobianXi(const Vec3& xi, double theta) const noexcept;
  /// B̄ = ∂f/∂u = K⁻¹ M₀⁻¹ B (eq. 24).
  Mat34 jacobianU(double theta) const noexcept;

  /// u_r = B⁺ M₀ K (ξ̇_r − c(ξ_r, θ)): the minimum-norm input that realises the reference
  /// acceleration ξ̇_r at velocity ξ_r (SPEC §6).
  Vec4 referenceInput(const Vec3& xi_r, const Vec3& xi_r_dot, double theta) const noexcept;

  /// Ã, B̃ of eq. 25–26 about (ξ_r, θ) with sample time T.
  DiscreteErrorModel discretise(const Vec3& xi_r, double theta, double T) const noexcept;

 private:
  RobotParams params_;
  Vec2 g_;
  Mat3 m0_;
  Mat3 m0inv_;
  Vec4 lambda_;
};

}  // namespace walker::model
