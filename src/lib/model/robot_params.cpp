#include "walker/model/robot_params.hpp"

#include <cmath>
#include <sstream>

namespace walker::model {

Vec2 RobotParams::cogBody() const noexcept {
  return cog_offset_m * Vec2(std::cos(cog_direction_rad), std::sin(cog_direction_rad));
}

namespace {
std::string positive(const char* name, double v) {
  if (std::isfinite(v) && v > 0.0) return {};
  std::ostringstream s;
  s << name << " must be a finite number > 0, got " << v;
  return s.str();
}
}  // namespace

std::string RobotParams::validate() const {
  for (auto [name, v] :
       {std::pair{"robot_mass_kg", robot_mass_kg}, std::pair{"patient_mass_kg", patient_mass_kg},
        std::pair{"wheel_distance_m", wheel_distance_m}, std::pair{"inertia_kgm2", inertia_kgm2}}) {
    if (auto e = positive(name, v); !e.empty()) return e;
  }
  if (!std::isfinite(cog_offset_m) || cog_offset_m < 0.0 || cog_offset_m >= wheel_distance_m) {
    std::ostringstream s;
    s << "cog_offset_m must be finite and in [0, wheel_distance_m = " << wheel_distance_m
      << "), got " << cog_offset_m;
    return s.str();
  }
  if (!std::isfinite(cog_direction_rad)) return "cog_direction_rad must be finite";
  return {};
}

}  // namespace walker::model
