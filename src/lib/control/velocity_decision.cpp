#include "walker/control/velocity_decision.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace walker::control {

namespace {
constexpr double kMatchedReward = 100.0;  // eq. 5
constexpr double kMismatchScale = 1000.0;

constexpr std::size_t index(SpeedState s) noexcept {
  return static_cast<std::size_t>(s);
}
constexpr std::size_t index(SpeedAction a) noexcept {
  return static_cast<std::size_t>(a);
}

/// eq. 4: the change of the set-point an action makes.
double change(SpeedAction a, double step) noexcept {
  switch (a) {
    case SpeedAction::kSpeedUp:
      return step;
    case SpeedAction::kKeep:
      return 0.0;
    case SpeedAction::kSlowDown:
      return -step;
  }
  return 0.0;
}
}  // namespace

SpeedState classifySpeed(double v, double patient_v, double tolerance) noexcept {
  if (v < patient_v - tolerance) return SpeedState::kSlower;
  if (v > patient_v + tolerance) return SpeedState::kFaster;
  return SpeedState::kMatched;
}

double speedReward(double v, double patient_v, double tolerance) noexcept {
  const double mismatch = std::abs(v - patient_v);
  return mismatch <= tolerance ? kMatchedReward : -kMismatchScale * mismatch;
}

std::string VelocityDecisionParams::validate() const {
  std::ostringstream s;
  auto fraction = [&](const char* name, double v, bool open_low) {
    if (!s.str().empty()) return;
    if (!std::isfinite(v) || v > 1.0 || (open_low ? v <= 0.0 : v < 0.0))
      s << name << " must be in " << (open_low ? "(0, 1]" : "[0, 1]") << ", got " << v;
  };
  fraction("learning_rate", learning_rate, true);
  fraction("discount", discount, false);
  fraction("greedy_probability", greedy_probability, false);
  auto positive = [&](const char* name, const Vec3& v) {
    if (s.str().empty() && !(v.allFinite() && (v.array() > 0.0).all()))
      s << name << " must be finite and > 0 on every axis";
  };
  positive("step", step);
  positive("tolerance", tolerance);
  positive("limit", limit);
  return s.str();
}

VelocityDecision::VelocityDecision(const VelocityDecisionParams& params, std::uint64_t seed)
    : params_(params), rng_(seed) {
  if (auto e = params.validate(); !e.empty()) throw std::invalid_argument("active.decision." + e);
  for (auto& table : q_)
    for (auto& row : table)
      row.fill(0.0);
}

SpeedAction VelocityDecision::choose(const QTable& q, SpeedState s) noexcept {
  const auto& row = q[index(s)];
  if (rng_.uniform() >= params_.greedy_probability) {
    ++explorations_;
    // uniform() < 1, so the index is 0, 1 or 2; the min guards the rounding of the product.
    const auto pick = static_cast<std::size_t>(rng_.uniform() * static_cast<double>(kSpeedActions));
    return static_cast<SpeedAction>(std::min(pick, kSpeedActions - 1));
  }
  const double best = *std::max_element(row.begin(), row.end());
  std::size_t ties = 0;
  for (double v : row)
    ties += v == best ? 1 : 0;
  // The k-th of the tied maxima, k drawn uniformly: no action is favoured by its index.
  std::size_t k = 0;
  if (ties > 1)
    k = std::min(static_cast<std::size_t>(rng_.uniform() * static_cast<double>(ties)), ties - 1);
  for (std::size_t a = 0; a < kSpeedActions; ++a) {
    if (row[a] != best) continue;
    if (k == 0) return static_cast<SpeedAction>(a);
    --k;
  }
  return SpeedAction::kKeep;  // unreachable: row has at least one maximum
}

const Vec3& VelocityDecision::decide(const Vec3& patient_velocity,
                                     const Vec3& prescribed_change) noexcept {
  if (!patient_velocity.allFinite() || !prescribed_change.allFinite()) return v_;
  const double alpha = params_.learning_rate;
  for (int axis = 0; axis < kDof; ++axis) {
    QTable& q = q_[axis];
    const double v = v_[axis];
    const double big_v = patient_velocity[axis];
    const double tau = params_.tolerance[axis];
    const SpeedState s = classifySpeed(v, big_v, tau);
    const double r = speedReward(v, big_v, tau);  // eq. 5: the outcome of the last action
    const bool terminal = params_.hold_when_matched && s == SpeedState::kMatched;
    SpeedAction a = SpeedAction::kKeep;
    if (!terminal) a = choose(q, s);
    if (pending_[axis]) {
      double& q_sa = q[index(last_state_[axis])][index(last_action_[axis])];
      const double successor = terminal ? 0.0 : params_.discount * q[index(s)][index(a)];
      q_sa += alpha * (r + successor - q_sa);  // eq. 6
    }
    pending_[axis] = !terminal;
    last_state_[axis] = s;
    last_action_[axis] = a;
    const double lim = params_.limit[axis];
    const double follow = params_.follow_prescription ? prescribed_change[axis] : 0.0;
    v_[axis] = std::clamp(v + follow + change(a, params_.step[axis]), -lim, lim);
  }
  return v_;
}

void VelocityDecision::restart(const Vec3& v0) noexcept {
  v_ = v0.allFinite() ? v0.cwiseMax(-params_.limit).cwiseMin(params_.limit) : Vec3(Vec3::Zero());
  pending_.fill(false);
}

bool VelocityDecision::setQ(const AxisQTables& q) noexcept {
  for (const auto& table : q)
    for (const auto& row : table)
      for (double v : row)
        if (!std::isfinite(v)) return false;
  q_ = q;
  return true;
}

}  // namespace walker::control
