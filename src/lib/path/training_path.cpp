#include "walker/path/training_path.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace walker::path {

TrainingPath::TrainingPath(const Vec2& start, const Vec2& final_velocity, double rate_per_s,
                           double heading_rad)
    : start_(start), final_velocity_(final_velocity), rate_(rate_per_s), heading_(heading_rad) {
  if (!start.allFinite() || !final_velocity.allFinite() || !std::isfinite(heading_rad))
    throw std::invalid_argument("path.training: start, velocity and heading must be finite");
  if (!(rate_per_s > 0.0) || !std::isfinite(rate_per_s))
    throw std::invalid_argument("path.training.rate_per_s must be a finite number > 0");
}

PathSample TrainingPath::at(double t) const noexcept {
  PathSample out;
  if (!(t >= 0.0)) {  // before the start (and for NaN): standing at the start
    out.pose << start_, heading_;
    return out;
  }
  const double decay = std::exp(-rate_ * t);
  // t + (e^{−λt} − 1)/λ written with expm1 so that it stays accurate for small λt.
  const double travelled = t + std::expm1(-rate_ * t) / rate_;
  out.pose << start_ + travelled * final_velocity_, heading_;
  out.velocity << (1.0 - decay) * final_velocity_, 0.0;
  out.acceleration << rate_ * decay * final_velocity_, 0.0;
  return out;
}

double TrainingPath::duration() const noexcept {
  return std::numeric_limits<double>::infinity();
}

}  // namespace walker::path
