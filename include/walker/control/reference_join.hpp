#pragma once
// Arming without a jerk: the reference a controller follows when TRACK or ACTIVE begins.
//
// A prescription is a function of time that knows nothing of where the walker stands. Handing
// it to the controller as is makes the first cycle a step: the walker at rest, 45° off the
// path's heading, gets the full heading error at once and answers with full force and 0.65 rad/s
// of spin (what every scenario did before). The join starts the reference at the walker's own
// pose and velocity and fades the difference out:
//
//   r(τ) = x_d(τ) + o(τ),  o(0) = X(0) − x_d(0),  ȯ(0) = Ẋ(0) − ẋ_d(0),  ö(0) = −ẍ_d(0),
//   o(T) = ȯ(T) = ö(T) = 0
//
// with o a quintic per axis (the minimum-jerk polynomial with these six boundary conditions),
// one duration T for x and y together and one for the heading. T is the shortest duration for
// which the offset's speed, acceleration and jerk stay within the join's limits (the speed limit
// never below the walker's own initial speed difference, which the join cannot undo at once).
// After T the reference is the prescription itself. τ = 0 is the moment the mode was entered,
// which is also time 0 of the prescription.
//
// With `enabled = false` the reference is the prescription from the first cycle on: the papers'
// step start, kept as a scenario setting.
//
// ReferenceJoin is a path::Path, so a controller that looks ahead (the MPC) evaluates the joined
// reference along its horizon. start() and at() allocate nothing (start() searches T with a
// fixed number of polynomial evaluations).
#include <array>
#include <string>

#include "walker/path/path.hpp"

namespace walker::control {

struct JoinLimits {
  bool enabled = true;
  double max_speed_mps = 0.5;
  double max_accel_mps2 = 0.5;
  double max_jerk_mps3 = 1.0;
  double max_rate_rps = 0.5;
  double max_angular_accel_rps2 = 0.5;
  double max_angular_jerk_rps3 = 1.0;
  /// Empty when usable, else the first problem naming the field.
  std::string validate() const;
};

/// o(τ) on [0, T], o(τ ≥ T) = 0: one coefficient vector per axis group (2 for x, y; 1 for θ).
template <int N>
struct QuinticOffset {
  using V = Eigen::Matrix<double, N, 1>;
  double duration_s = 0.0;
  std::array<V, 6> c{};  // o(τ) = Σ c_i τ^i
  /// From o(0), ȯ(0), ö(0) to rest at the origin in `duration_s`.
  static QuinticOffset fit(const V& o0, const V& v0, const V& a0, double duration_s) noexcept;
  V value(double tau) const noexcept;
  V rate(double tau) const noexcept;
  V accel(double tau) const noexcept;
  V jerk(double tau) const noexcept;
};

class ReferenceJoin final : public path::Path {
 public:
  /// Throws std::invalid_argument naming the field for unusable limits.
  explicit ReferenceJoin(const JoinLimits& limits);

  /// Starts joining `prescription` (not owned; must outlive the join) from the walker's pose and
  /// velocity. Time 0 of at() is now, and time 0 of the prescription.
  void start(const path::Path& prescription, const Vec3& pose, const Vec3& velocity) noexcept;

  path::PathSample at(double t_s) const noexcept override;
  double duration() const noexcept override;

  /// Seconds until the reference is the prescription itself (0 with the join disabled).
  double joinDurationS() const noexcept;
  const QuinticOffset<2>& translation() const noexcept { return xy_; }
  const QuinticOffset<1>& rotation() const noexcept { return th_; }
  const JoinLimits& limits() const noexcept { return limits_; }

 private:
  JoinLimits limits_;
  const path::Path* prescription_ = nullptr;
  QuinticOffset<2> xy_;
  QuinticOffset<1> th_;
};

}  // namespace walker::control
