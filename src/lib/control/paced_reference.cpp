#include "walker/control/paced_reference.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace walker::control {

std::string PacingParams::validate() const {
  std::ostringstream s;
  if (!(std::isfinite(wait_start_m) && wait_start_m >= 0.0))
    s << "wait_start_m must be >= 0, got " << wait_start_m;
  else if (!(std::isfinite(wait_full_m) && wait_full_m > wait_start_m))
    s << "wait_full_m must be > wait_start_m (" << wait_start_m << "), got " << wait_full_m;
  else if (!(std::isfinite(max_rate_change_per_s) && max_rate_change_per_s > 0.0))
    s << "max_rate_change_per_s must be > 0, got " << max_rate_change_per_s;
  else if (!(std::isfinite(caution_pace_scale) && caution_pace_scale > 0.0 &&
             caution_pace_scale <= 1.0))
    s << "caution_pace_scale must be in (0, 1], got " << caution_pace_scale;
  else if (!(std::isfinite(caution_rate_change_per_s) && caution_rate_change_per_s > 0.0))
    s << "caution_rate_change_per_s must be > 0, got " << caution_rate_change_per_s;
  else if (!(std::isfinite(caution_lag_scale) && caution_lag_scale > 0.0 &&
             caution_lag_scale <= 1.0))
    s << "caution_lag_scale must be in (0, 1], got " << caution_lag_scale;
  return s.str();
}

PacedReference::PacedReference(const PacingParams& params) : p_(params) {
  if (auto e = p_.validate(); !e.empty()) throw std::invalid_argument("pacing." + e);
}

void PacedReference::start(const path::Path& base) noexcept {
  base_ = &base;
  tau_ = 0.0;
  rho_ = 1.0;
  now_s_ = 0.0;
  recovering_ = false;
}

void PacedReference::advance(double now_s, double lag_m, bool caution) noexcept {
  const double elapsed = now_s - now_s_;
  const double dt = std::isfinite(elapsed) && elapsed > 0.0 ? elapsed : 0.0;
  // The clock ran at the last cycle's pace since the last cycle: at(now) is where that pace
  // has brought the reference (a mode's first cycle is τ = 0, the prescription's start).
  tau_ += rho_ * dt;
  now_s_ = now_s;
  double target = 1.0;
  double slew = p_.max_rate_change_per_s;
  if (p_.enabled) {
    const double k = caution ? p_.caution_lag_scale : 1.0;
    const double start = k * p_.wait_start_m, full = k * p_.wait_full_m;
    // A lag that is not a number pauses the prescription: waiting is the safe side.
    target = std::isnan(lag_m) ? 0.0 : std::clamp((full - lag_m) / (full - start), 0.0, 1.0);
    if (caution) {
      target = std::min(target, p_.caution_pace_scale);
      recovering_ = true;
    }
    // During CAUTION and until the pace is back where the lag puts it, the gentler rate.
    if (recovering_) slew = p_.caution_rate_change_per_s;
  }
  const double step = slew * dt;
  rho_ = std::clamp(target, rho_ - step, rho_ + step);
  if (!caution && rho_ == target) recovering_ = false;
}

path::PathSample PacedReference::at(double t_s) const noexcept {
  if (base_ == nullptr) return {};
  path::PathSample s = base_->at(tau_ + rho_ * (t_s - now_s_));
  s.velocity *= rho_;
  s.acceleration *= rho_ * rho_;
  return s;
}

double PacedReference::duration() const noexcept {
  if (base_ == nullptr) return 0.0;
  const double rest = base_->duration() - tau_;
  if (!std::isfinite(rest)) return rest;
  return rho_ > 0.0 ? now_s_ + rest / rho_ : std::numeric_limits<double>::infinity();
}

}  // namespace walker::control
