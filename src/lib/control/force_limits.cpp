#include "walker/control/force_limits.hpp"

#include <cmath>
#include <sstream>

namespace walker::control {

std::string ForceLimits::validate() const {
  std::ostringstream s;
  if (!std::isfinite(max_force_n) || max_force_n <= 0.0)
    s << "max_force_n must be a finite number > 0, got " << max_force_n;
  else if (!std::isfinite(max_rate_nps) || max_rate_nps <= 0.0)
    s << "max_rate_nps must be a finite number > 0, got " << max_rate_nps;
  return s.str();
}

Vec4 limitForce(const Vec4& desired, const Vec4& previous, const ForceLimits& limits,
                double dt_s) noexcept {
  const double step = limits.max_rate_nps * dt_s;
  const Vec4 rated = desired.array().max(previous.array() - step).min(previous.array() + step);
  return rated.cwiseMax(-limits.max_force_n).cwiseMin(limits.max_force_n);
}

}  // namespace walker::control
