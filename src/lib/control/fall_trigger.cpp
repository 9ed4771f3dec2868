#include "walker/control/fall_trigger.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace walker::control {

namespace {
constexpr double kMovingMps = 0.05;  // below it the walker "stands": the lag is |d|

bool nonNegative(double v) {
  return std::isfinite(v) && v >= 0.0;
}
bool positive(double v) {
  return std::isfinite(v) && v > 0.0;
}
}  // namespace

std::string FallTriggerParams::validate() const {
  std::ostringstream s;
  if (!nonNegative(displacement_m))
    s << "displacement_m must be >= 0 (0: off), got " << displacement_m;
  else if (!nonNegative(speed_gap_mps))
    s << "speed_gap_mps must be >= 0 (0: off), got " << speed_gap_mps;
  else if (!nonNegative(lean_rad))
    s << "lean_rad must be >= 0 (0: off), got " << lean_rad;
  else if (!nonNegative(displacement_leak_s))
    s << "displacement_leak_s must be >= 0 (0: no leak), got " << displacement_leak_s;
  else if (!positive(speed_gap_filter_s))
    s << "speed_gap_filter_s must be > 0, got " << speed_gap_filter_s;
  else if (!positive(lean_filter_s))
    s << "lean_filter_s must be > 0, got " << lean_filter_s;
  else if (!support_point_body.allFinite())
    s << "support_point must be finite";
  return s.str();
}

FallTrigger::FallTrigger(const FallTriggerParams& params) : p_(params) {
  if (auto e = p_.validate(); !e.empty()) throw std::invalid_argument("trigger." + e);
}

void FallTrigger::reset() noexcept {
  d_.setZero();
  lag_ = 0.0;
  gap_ = 0.0;
  sources_ = 0;
}

std::uint8_t FallTrigger::update(const FallTriggerInput& in) noexcept {
  const double dt = std::isfinite(in.dt_s) && in.dt_s > 0.0 ? in.dt_s : 0.0;
  if (in.patient_fresh && in.walker_fresh) {
    // The support point's velocity: the walker's, plus the rotation's θ̇ × R(θ)s.
    const double c = std::cos(in.walker_pose.z()), s = std::sin(in.walker_pose.z());
    const Vec2 r(c * p_.support_point_body.x() - s * p_.support_point_body.y(),
                 s * p_.support_point_body.x() + c * p_.support_point_body.y());
    const Vec2 v_support =
        in.walker_velocity.head<2>() + in.walker_velocity.z() * Vec2(-r.y(), r.x());
    const Vec2 gap = in.patient_velocity.head<2>() - v_support;
    const Vec2 leak =
        p_.displacement_leak_s > 0.0 ? Vec2(d_ / p_.displacement_leak_s) : Vec2::Zero();
    d_ += dt * (gap - leak);
    // Behind, along the walker's motion: the gait's sideways sway (±0.1 m/s) is no sign.
    const double speed = in.walker_velocity.head<2>().norm();
    const Vec2 along =
        speed > kMovingMps ? Vec2(in.walker_velocity.head<2>() / speed) : Vec2::Zero();
    const double falling_behind = speed > kMovingMps ? std::max(0.0, -gap.dot(along)) : gap.norm();
    gap_ += std::min(1.0, dt / p_.speed_gap_filter_s) * (falling_behind - gap_);
    lag_ = speed > kMovingMps ? std::max(0.0, -d_.dot(along)) : d_.norm();
  }
  if (in.lean_fresh && std::isfinite(in.lean_rad)) {
    const double tilt = in.lean_rad;
    lean_ = lean_valid_ ? lean_ + std::min(1.0, dt / p_.lean_filter_s) * (tilt - lean_) : tilt;
    lean_valid_ = true;
  }
  std::uint8_t src = 0;
  if (p_.lstm && in.lstm_alarm) src |= kSourceLstm;
  if (p_.displacement_m > 0.0 && lag_ > p_.displacement_m) src |= kSourceDisplacement;
  if (p_.speed_gap_mps > 0.0 && gap_ > p_.speed_gap_mps) src |= kSourceSpeedGap;
  if (p_.lean_rad > 0.0 && lean_valid_ && lean_ > p_.lean_rad) src |= kSourceLean;
  sources_ = src;
  return sources_;
}

}  // namespace walker::control
