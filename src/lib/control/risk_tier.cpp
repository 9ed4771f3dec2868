#include "walker/control/risk_tier.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace walker::control {

namespace {
bool nonNegative(double v) {
  return std::isfinite(v) && v >= 0.0;
}
constexpr std::uint8_t kLagSources = kSourceDisplacement | kSourceSpeedGap;
}  // namespace

const char* toString(Tier t) noexcept {
  switch (t) {
    case Tier::kNone:
      return "none";
    case Tier::kCaution:
      return "caution";
    case Tier::kFallGuard:
      return "fall_guard";
  }
  return "?";
}

std::string CautionParams::validate() const {
  std::ostringstream s;
  if (!nonNegative(lag_m))
    s << "lag_m must be >= 0 (0: off), got " << lag_m;
  else if (!nonNegative(speed_gap_mps))
    s << "speed_gap_mps must be >= 0 (0: off), got " << speed_gap_mps;
  else if (!nonNegative(lean_rad))
    s << "lean_rad must be >= 0 (0: off), got " << lean_rad;
  else if (!(nonNegative(min_dwell_s) && min_dwell_s <= 60.0))
    s << "min_dwell_s must be in [0, 60] s, got " << min_dwell_s;
  return s.str();
}

RiskTier::RiskTier(const CautionParams& params) : p_(params) {
  if (auto e = p_.validate(); !e.empty()) throw std::invalid_argument("caution." + e);
}

void RiskTier::reset() noexcept {
  tier_ = Tier::kNone;
  sources_ = 0;
  caution_sources_ = 0;
  in_tier_s_ = 0.0;
}

void RiskTier::enter(Tier t) noexcept {
  if (t == tier_) return;
  if (tier_ == Tier::kCaution) ++caution_exits_;
  if (t == Tier::kCaution) ++caution_entries_;
  tier_ = t;
  in_tier_s_ = 0.0;
}

Tier RiskTier::update(const RiskInput& in) noexcept {
  const double dt = std::isfinite(in.dt_s) && in.dt_s > 0.0 ? in.dt_s : 0.0;
  in_tier_s_ += dt;
  // What CAUTION sees: the predictor's CAUTION alarm and the lean only with a fresh IMU; the
  // lag and the speed gap only where the patient does not lead. The trigger's own sources
  // (FALL_GUARD's evidence, when the supervisor does not act on it: supervisor.fall_guard
  // false) are at least CAUTION.
  const std::uint8_t mask = in.leading ? static_cast<std::uint8_t>(~kLagSources) : 0xFF;
  std::uint8_t cs = 0;
  if (in.imu_fresh) {
    if (p_.lstm && in.caution_alarm) cs |= kSourceLstm;
    if (p_.lean_rad > 0.0 && in.lean_valid && in.lean_rad > p_.lean_rad) cs |= kSourceLean;
  }
  if (p_.lag_m > 0.0 && in.lag_m > p_.lag_m) cs |= kSourceDisplacement;
  if (p_.speed_gap_mps > 0.0 && in.speed_gap_mps > p_.speed_gap_mps) cs |= kSourceSpeedGap;
  cs = static_cast<std::uint8_t>((cs | in.guard_sources) & mask);
  caution_sources_ = cs;

  if (in.guard_mode) {
    if (tier_ != Tier::kFallGuard) {
      enter(Tier::kFallGuard);
      ++guard_entries_;
      sources_ = in.guard_sources;
      for (std::size_t b = 0; b < guard_by_source_.size(); ++b)
        if ((sources_ & (1U << b)) != 0) ++guard_by_source_[b];
    }
    return tier_;
  }
  if (!in.acting || !in.imu_fresh) {
    // Outside TRACK and ACTIVE nothing eases; without a fresh IMU nothing is known of the
    // predictor's alarm or the lean — the supervisor acts on the stale input.
    enter(Tier::kNone);
    sources_ = 0;
    return tier_;
  }
  if (tier_ != Tier::kCaution) {
    if (cs != 0) {
      enter(Tier::kCaution);
      sources_ = cs;
    } else {
      enter(Tier::kNone);
      sources_ = 0;
    }
    return tier_;
  }
  // CAUTION: held while a source holds it, and for at least min_dwell_s.
  if (cs != 0) {
    sources_ = cs;
  } else if (in_tier_s_ >= p_.min_dwell_s - 1e-9) {
    enter(Tier::kNone);
    sources_ = 0;
  }
  return tier_;
}

}  // namespace walker::control
