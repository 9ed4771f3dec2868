#pragma once
#include <cmath>
#include <numbers>

namespace walker::util {

/// Wraps an angle to (−π, π]; used wherever a heading error feeds a controller so that a
/// reference of π/4 and a heading of 2π + π/4 are "on target".
inline double wrapAngle(double a) noexcept {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  a = std::fmod(a + std::numbers::pi, kTwoPi);
  if (a <= 0.0) a += kTwoPi;
  return a - std::numbers::pi;
}

}  // namespace walker::util
