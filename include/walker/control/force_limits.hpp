#pragma once
// Wheel force limits every controller honours (SPEC §3: |fᵢ| ≤ 60 N, |Δfᵢ| ≤ 600 N/s).
#include <string>

#include "walker/model/types.hpp"

namespace walker::control {

struct ForceLimits {
  double max_force_n = 60.0;
  double max_rate_nps = 600.0;
  std::string validate() const;
};

/// Clamps `desired` to the rate limit around `previous` (over `dt_s`) and then to ±max_force.
/// Rate first, so that a limit step from saturation back to zero is also rate-limited.
Vec4 limitForce(const Vec4& desired, const Vec4& previous, const ForceLimits& limits,
                double dt_s) noexcept;

}  // namespace walker::control
