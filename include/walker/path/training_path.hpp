#pragma once
// The active-training path of paper 001 §4: a straight walk that starts at rest and approaches
// a constant velocity exponentially,
//
//   x_d(t) = p₀ + v_∞ (t + (e^{−λt} − 1) / λ),   ẋ_d = v_∞ (1 − e^{−λt}),   ẍ_d = v_∞ λ e^{−λt}
//
// per planar axis, with a constant heading θ_d. The paper's x_d = y_d = t + 2e^{−0.5t},
// θ_d = π/4 is p₀ = (2, 2) m, v_∞ = (1, 1) m/s, λ = 0.5 1/s. Before t = 0 the path holds its
// start at rest; it has no end (an active-training repetition ends after a configured time).
#include "walker/path/path.hpp"

namespace walker::path {

class TrainingPath final : public Path {
 public:
  /// Throws std::invalid_argument for a non-finite argument or λ ≤ 0.
  TrainingPath(const Vec2& start, const Vec2& final_velocity, double rate_per_s,
               double heading_rad);
  PathSample at(double t_s) const noexcept override;
  double duration() const noexcept override;

 private:
  Vec2 start_;
  Vec2 final_velocity_;
  double rate_;
  double heading_;
};

}  // namespace walker::path
