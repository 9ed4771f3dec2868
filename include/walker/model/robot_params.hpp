#pragma once
#include <numbers>
#include <string>

#include "walker/model/types.hpp"

namespace walker::model {

/// Physical parameters of walker + patient (SPEC §3; paper 001 §4 values, used for both papers).
/// The COG of robot + patient sits at g = r₀ (cos β, sin β) in the body frame: the patient's
/// weight shifts it away from the geometric centre.
struct RobotParams {
  double robot_mass_kg = 58.0;    // M
  double patient_mass_kg = 60.0;  // m
  double wheel_distance_m = 0.4;  // L: centre to each wheel
  double inertia_kgm2 = 27.7;     // I₀ of the robot about its centre
  double cog_offset_m = 0.04;     // r₀ (the paper's "0.4(1+rand) kg" is garbled; SPEC §3)
  double cog_direction_rad = std::numbers::pi / 4.0;  // β, paper 001 §4

  Vec2 cogBody() const noexcept;
  /// Empty when the parameters describe a physical walker, else the first problem, naming
  /// the field ("robot_mass_kg must be > 0, got -3").
  std::string validate() const;
};

}  // namespace walker::model
