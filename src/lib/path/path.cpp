#include "walker/path/path.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace walker::path {

EllipsePath::EllipsePath(double semi_x_m, double semi_y_m, double pace, double heading_rad,
                         const Vec2& centre)
    : a_(semi_x_m),
      b_(semi_y_m),
      omega_(1.0 / (10.0 * pace)),
      heading_(heading_rad),
      centre_(centre) {
  if (!(pace > 0.0) || !std::isfinite(pace)) throw std::invalid_argument("path.pace must be > 0");
}

PathSample EllipsePath::at(double t) const noexcept {
  const double c = std::cos(omega_ * t);
  const double s = std::sin(omega_ * t);
  const double w2 = omega_ * omega_;
  PathSample out;
  out.pose << centre_.x() + a_ * c, centre_.y() + b_ * s, heading_;
  out.velocity << -a_ * omega_ * s, b_ * omega_ * c, 0.0;
  out.acceleration << -a_ * w2 * c, -b_ * w2 * s, 0.0;
  return out;
}

double EllipsePath::duration() const noexcept {
  return std::numeric_limits<double>::infinity();
}

LinePath::LinePath(const Vec2& start, double direction_rad, double speed_mps, double length_m,
                   double heading_rad)
    : start_(start),
      dir_(std::cos(direction_rad), std::sin(direction_rad)),
      speed_(speed_mps),
      length_(length_m),
      heading_(heading_rad) {
  if (!(speed_mps > 0.0)) throw std::invalid_argument("path.speed_mps must be > 0");
  if (!(length_m > 0.0)) throw std::invalid_argument("path.length_m must be > 0");
}

PathSample LinePath::at(double t) const noexcept {
  const double s = std::clamp(t, 0.0, duration()) * speed_;
  PathSample out;
  out.pose << start_ + s * dir_, heading_;
  if (t >= 0.0 && t < duration()) out.velocity << speed_ * dir_, 0.0;
  return out;
}

double LinePath::duration() const noexcept {
  return length_ / speed_;
}

SampledPath::SampledPath(std::vector<Knot> knots) : knots_(std::move(knots)) {
  if (knots_.size() < 2) throw std::invalid_argument("path: a sampled path needs >= 2 points");
  for (std::size_t i = 0; i < knots_.size(); ++i) {
    if (!std::isfinite(knots_[i].t_s) || !knots_[i].pose.allFinite())
      throw std::invalid_argument("path: point " + std::to_string(i) + " is not finite");
    if (i > 0 && !(knots_[i].t_s > knots_[i - 1].t_s))
      throw std::invalid_argument("path: times must increase strictly (point " + std::to_string(i) +
                                  ")");
  }
  // Tangents: one-sided at the ends, central elsewhere (Catmull–Rom on a non-uniform grid).
  const std::size_t n = knots_.size();
  tangents_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t lo = i == 0 ? 0 : i - 1;
    const std::size_t hi = i + 1 == n ? n - 1 : i + 1;
    tangents_[i] = (knots_[hi].pose - knots_[lo].pose) / (knots_[hi].t_s - knots_[lo].t_s);
  }
  tangents_.front().setZero();  // start and end at rest
  tangents_.back().setZero();
}

std::unique_ptr<SampledPath> SampledPath::polyline(const std::vector<Vec3>& waypoints,
                                                   double speed_mps) {
  if (!(speed_mps > 0.0)) throw std::invalid_argument("path.speed_mps must be > 0");
  std::vector<Knot> knots;
  double t = 0.0;
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    if (i > 0) {
      const double d = (waypoints[i].head<2>() - waypoints[i - 1].head<2>()).norm();
      if (!(d > 0.0))
        throw std::invalid_argument("path: waypoint " + std::to_string(i) +
                                    " repeats the one before");
      t += d / speed_mps;
    }
    knots.push_back({t, waypoints[i]});
  }
  return std::make_unique<SampledPath>(std::move(knots));
}

PathSample SampledPath::at(double t) const noexcept {
  PathSample out;
  if (t <= knots_.front().t_s) {
    out.pose = knots_.front().pose;
    return out;
  }
  if (t >= knots_.back().t_s) {
    out.pose = knots_.back().pose;
    return out;
  }
  const auto it = std::upper_bound(knots_.begin(), knots_.end(), t,
                                   [](double v, const Knot& k) { return v < k.t_s; });
  const std::size_t i = static_cast<std::size_t>(it - knots_.begin()) - 1;
  const double h = knots_[i + 1].t_s - knots_[i].t_s;
  const double s = (t - knots_[i].t_s) / h;
  const Vec3& p0 = knots_[i].pose;
  const Vec3& p1 = knots_[i + 1].pose;
  const Vec3 m0 = tangents_[i] * h;
  const Vec3 m1 = tangents_[i + 1] * h;
  // Cubic Hermite basis and its derivatives with respect to s.
  const double s2 = s * s;
  const double s3 = s2 * s;
  out.pose = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 +
             (s3 - s2) * m1;
  out.velocity = ((6 * s2 - 6 * s) * p0 + (3 * s2 - 4 * s + 1) * m0 + (-6 * s2 + 6 * s) * p1 +
                  (3 * s2 - 2 * s) * m1) /
                 h;
  out.acceleration =
      ((12 * s - 6) * p0 + (6 * s - 4) * m0 + (-12 * s + 6) * p1 + (6 * s - 2) * m1) / (h * h);
  return out;
}

double SampledPath::duration() const noexcept {
  return knots_.back().t_s;
}

}  // namespace walker::path
