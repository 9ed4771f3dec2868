#include "walker/control/reference_join.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "walker/util/angle.hpp"

namespace walker::control {

namespace {

constexpr double kMinDurationS = 0.05;
constexpr double kMaxDurationS = 60.0;
constexpr int kGrid = 64;        // candidate durations, log-spaced over [kMin, kMax]
constexpr int kChecks = 64;      // samples of the offset's derivatives per candidate
constexpr int kBisections = 20;  // then T to ~1e-6 of its grid step

struct Limits {
  double speed, accel, jerk;
};

/// The largest of |ȯ|/speed, |ö|/accel, |o⃛|/jerk over [0, T] (sampled, endpoints included):
/// ≤ 1 is within the limits.
template <int N>
double worst(const QuinticOffset<N>& o, const Limits& l) noexcept {
  double w = 0.0;
  for (int i = 0; i <= kChecks; ++i) {
    const double tau = o.duration_s * i / kChecks;
    w = std::max({w, o.rate(tau).norm() / l.speed, o.accel(tau).norm() / l.accel,
                  o.jerk(tau).norm() / l.jerk});
  }
  return w;
}

/// The shortest duration within the limits; when none is (an initial acceleration that a
/// longer join turns into ever more speed), the duration that exceeds them least.
template <int N>
QuinticOffset<N> shortestWithin(const typename QuinticOffset<N>::V& o0,
                                const typename QuinticOffset<N>::V& v0,
                                const typename QuinticOffset<N>::V& a0, Limits l) noexcept {
  using Q = QuinticOffset<N>;
  if (o0.norm() < 1e-12 && v0.norm() < 1e-12 && a0.norm() < 1e-12) return Q::fit(o0, v0, a0, 0.0);
  // What the join cannot undo at once it need not: the initial differences themselves.
  l.speed = std::max(l.speed, v0.norm());
  l.accel = std::max(l.accel, a0.norm());
  const double ratio = std::pow(kMaxDurationS / kMinDurationS, 1.0 / (kGrid - 1));
  double best_t = kMaxDurationS;
  double best_w = std::numeric_limits<double>::infinity();
  double previous = 0.0;
  for (int i = 0; i < kGrid; ++i) {
    const double t = kMinDurationS * std::pow(ratio, i);
    const double w = worst(Q::fit(o0, v0, a0, t), l);
    if (w <= 1.0) {  // the first feasible grid point: refine down towards the one before
      double lo = previous;
      double hi = t;
      for (int k = 0; k < kBisections && lo > 0.0; ++k) {
        const double mid = 0.5 * (lo + hi);
        (worst(Q::fit(o0, v0, a0, mid), l) <= 1.0 ? hi : lo) = mid;
      }
      return Q::fit(o0, v0, a0, hi);
    }
    if (w < best_w) {
      best_w = w;
      best_t = t;
    }
    previous = t;
  }
  return Q::fit(o0, v0, a0, best_t);
}

}  // namespace

std::string JoinLimits::validate() const {
  std::ostringstream s;
  const std::pair<const char*, double> values[] = {
      {"max_speed_mps", max_speed_mps},
      {"max_accel_mps2", max_accel_mps2},
      {"max_jerk_mps3", max_jerk_mps3},
      {"max_rate_rps", max_rate_rps},
      {"max_angular_accel_rps2", max_angular_accel_rps2},
      {"max_angular_jerk_rps3", max_angular_jerk_rps3}};
  for (const auto& [name, v] : values)
    if (!(std::isfinite(v) && v > 0.0)) {
      s << name << " must be a finite number > 0, got " << v;
      break;
    }
  return s.str();
}

template <int N>
QuinticOffset<N> QuinticOffset<N>::fit(const V& o0, const V& v0, const V& a0,
                                       double duration_s) noexcept {
  QuinticOffset q;
  q.duration_s = duration_s;
  for (V& c : q.c)
    c.setZero();
  if (!(duration_s > 0.0)) return q;
  const double T = duration_s;
  const double T2 = T * T;
  // The minimum-jerk quintic from (o0, v0, a0) to (0, 0, 0) in T.
  q.c[0] = o0;
  q.c[1] = v0;
  q.c[2] = 0.5 * a0;
  q.c[3] = (-10.0 * o0 - 6.0 * v0 * T - 1.5 * a0 * T2) / (T2 * T);
  q.c[4] = (15.0 * o0 + 8.0 * v0 * T + 1.5 * a0 * T2) / (T2 * T2);
  q.c[5] = (-6.0 * o0 - 3.0 * v0 * T - 0.5 * a0 * T2) / (T2 * T2 * T);
  return q;
}

template <int N>
typename QuinticOffset<N>::V QuinticOffset<N>::value(double t) const noexcept {
  if (!(t < duration_s)) return V::Zero();
  return c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
}

template <int N>
typename QuinticOffset<N>::V QuinticOffset<N>::rate(double t) const noexcept {
  if (!(t < duration_s)) return V::Zero();
  return c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])));
}

template <int N>
typename QuinticOffset<N>::V QuinticOffset<N>::accel(double t) const noexcept {
  if (!(t < duration_s)) return V::Zero();
  return 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]));
}

template <int N>
typename QuinticOffset<N>::V QuinticOffset<N>::jerk(double t) const noexcept {
  if (!(t < duration_s)) return V::Zero();
  return 6.0 * c[3] + t * (24.0 * c[4] + t * 60.0 * c[5]);
}

template struct QuinticOffset<1>;
template struct QuinticOffset<2>;

ReferenceJoin::ReferenceJoin(const JoinLimits& limits) : limits_(limits) {
  if (auto e = limits.validate(); !e.empty()) throw std::invalid_argument("join." + e);
}

void ReferenceJoin::start(const path::Path& prescription, const Vec3& pose,
                          const Vec3& velocity) noexcept {
  prescription_ = &prescription;
  xy_ = QuinticOffset<2>::fit(Vec2::Zero(), Vec2::Zero(), Vec2::Zero(), 0.0);
  th_ = QuinticOffset<1>::fit(Vec1::Zero(), Vec1::Zero(), Vec1::Zero(), 0.0);
  if (!limits_.enabled || !pose.allFinite() || !velocity.allFinite()) return;
  const path::PathSample d = prescription.at(0.0);
  if (!d.pose.allFinite() || !d.velocity.allFinite() || !d.acceleration.allFinite()) return;
  xy_ = shortestWithin<2>(pose.head<2>() - d.pose.head<2>(),
                          velocity.head<2>() - d.velocity.head<2>(), -d.acceleration.head<2>(),
                          {limits_.max_speed_mps, limits_.max_accel_mps2, limits_.max_jerk_mps3});
  th_ = shortestWithin<1>(
      Vec1(util::wrapAngle(pose.z() - d.pose.z())), Vec1(velocity.z() - d.velocity.z()),
      Vec1(-d.acceleration.z()),
      {limits_.max_rate_rps, limits_.max_angular_accel_rps2, limits_.max_angular_jerk_rps3});
}

path::PathSample ReferenceJoin::at(double t_s) const noexcept {
  if (prescription_ == nullptr) return {};
  path::PathSample s = prescription_->at(t_s);
  s.pose.head<2>() += xy_.value(t_s);
  s.velocity.head<2>() += xy_.rate(t_s);
  s.acceleration.head<2>() += xy_.accel(t_s);
  s.pose.z() += th_.value(t_s)[0];
  s.velocity.z() += th_.rate(t_s)[0];
  s.acceleration.z() += th_.accel(t_s)[0];
  return s;
}

double ReferenceJoin::duration() const noexcept {
  return prescription_ != nullptr ? prescription_->duration() : 0.0;
}

double ReferenceJoin::joinDurationS() const noexcept {
  return std::max(xy_.duration_s, th_.duration_s);
}

}  // namespace walker::control
