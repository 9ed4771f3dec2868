#pragma once
// Prescribed paths (SPEC §6): what the therapist asks the walker to follow. A path is a pure
// function of time giving the desired pose and its first two derivatives; `at()` allocates
// nothing and is safe on the real-time path.
#include <memory>
#include <vector>

#include "walker/model/types.hpp"

namespace walker::path {

struct PathSample {
  Vec3 pose = Vec3::Zero();          // x_d, y_d, θ_d
  Vec3 velocity = Vec3::Zero();      // ẋ_d
  Vec3 acceleration = Vec3::Zero();  // ẍ_d
};

class Path {
 public:
  virtual ~Path() = default;
  virtual PathSample at(double t_s) const noexcept = 0;
  /// Seconds until the path ends (it holds its last pose afterwards); +∞ for closed paths.
  virtual double duration() const noexcept = 0;
};

/// Paper 000 eq. 35 generalised: x_d = c_x + a cos(ω t), y_d = c_y + b sin(ω t), θ_d constant,
/// ω = 1/(10 s · pace). pace = 1 is the paper (up to 2 m/s), pace = 4 the default (≤ 0.5 m/s).
class EllipsePath final : public Path {
 public:
  EllipsePath(double semi_x_m, double semi_y_m, double pace, double heading_rad,
              const Vec2& centre = Vec2::Zero());
  PathSample at(double t_s) const noexcept override;
  double duration() const noexcept override;
  double angularRate() const noexcept { return omega_; }

 private:
  double a_, b_, omega_, heading_;
  Vec2 centre_;
};

/// Straight line from `start` along `direction_rad` at `speed_mps`, for `length_m`, with a
/// constant heading; the walker stops at the end.
class LinePath final : public Path {
 public:
  LinePath(const Vec2& start, double direction_rad, double speed_mps, double length_m,
           double heading_rad);
  PathSample at(double t_s) const noexcept override;
  double duration() const noexcept override;

 private:
  Vec2 start_, dir_;
  double speed_, length_, heading_;
};

/// Time-stamped poses (from a polyline of waypoints at a speed, or from a CSV file of
/// t, x, y, θ), interpolated with cubic Hermite splines whose tangents are finite differences,
/// so velocity is continuous. Times must be strictly increasing.
class SampledPath final : public Path {
 public:
  struct Knot {
    double t_s;
    Vec3 pose;
  };
  /// Throws std::invalid_argument for fewer than two knots, non-increasing or non-finite times.
  explicit SampledPath(std::vector<Knot> knots);
  /// Waypoints (x, y, θ) walked at constant `speed_mps` along straight segments.
  static std::unique_ptr<SampledPath> polyline(const std::vector<Vec3>& waypoints,
                                               double speed_mps);
  PathSample at(double t_s) const noexcept override;
  double duration() const noexcept override;

 private:
  std::vector<Knot> knots_;
  std::vector<Vec3> tangents_;
};

}  // namespace walker::path
