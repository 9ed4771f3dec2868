#include "walker/control/input_plausibility.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "walker/util/angle.hpp"

namespace walker::control {

namespace {

PlausibilityParams checked(const PlausibilityParams& p) {
  if (auto e = p.validate(); !e.empty()) throw std::invalid_argument("plausibility: " + e);
  return p;
}

}  // namespace

std::string PlausibilityParams::validate() const {
  std::ostringstream s;
  const std::pair<const char*, double> positive[] = {
      {"pose_max_speed_mps", pose_max_speed_mps},
      {"pose_max_rate_rps", pose_max_rate_rps},
      {"drive_tolerance_mps", drive_tolerance_mps},
      {"drive_disagreement_s", drive_disagreement_s}};
  for (const auto& [name, v] : positive)
    if (!(std::isfinite(v) && v > 0.0)) {
      s << name << " must be > 0, got " << v;
      return s.str();
    }
  const std::pair<const char*, double> margins[] = {{"pose_margin_m", pose_margin_m},
                                                    {"pose_margin_rad", pose_margin_rad}};
  for (const auto& [name, v] : margins)
    if (!(std::isfinite(v) && v >= 0.0)) {
      s << name << " must be >= 0, got " << v;
      return s.str();
    }
  return {};
}

double posePositionBound(const PlausibilityParams& p, double dt_s) noexcept {
  return p.pose_max_speed_mps * dt_s + p.pose_margin_m;
}

double poseHeadingBound(const PlausibilityParams& p, double dt_s) noexcept {
  return p.pose_max_rate_rps * dt_s + p.pose_margin_rad;
}

PosePlausibility::PosePlausibility(const PlausibilityParams& params) : params_(checked(params)) {}

bool PosePlausibility::accept(const Vec3& pose, std::int64_t t_ns, double max_dt_s) noexcept {
  if (have_reference_) {
    // Receipt times go forwards (one stamped before its reference is judged as simultaneous);
    // the reference is trusted for max_dt_s at most.
    const double dt =
        std::clamp(static_cast<double>(t_ns - reference_ns_) * 1e-9, 0.0, std::max(0.0, max_dt_s));
    const double moved = (pose.head<2>() - reference_.head<2>()).norm();
    const double turned = std::abs(util::wrapAngle(pose.z() - reference_.z()));
    if (!(moved <= posePositionBound(params_, dt) && turned <= poseHeadingBound(params_, dt))) {
      ++refused_;
      return false;
    }
  }
  have_reference_ = true;
  reference_ = pose;
  reference_ns_ = t_ns;
  return true;
}

DriveAgreement::DriveAgreement(const PlausibilityParams& params) : params_(checked(params)) {}

bool DriveAgreement::update(const Vec4& reported, const Vec4& implied, bool judged,
                            double dt_s) noexcept {
  if (!judged) {
    disagreeing_s_ = 0.0;
    return false;
  }
  last_ = (reported - implied).cwiseAbs().maxCoeff();
  disagreeing_s_ = last_ > params_.drive_tolerance_mps ? disagreeing_s_ + dt_s : 0.0;
  // Half a period of slack: the time is a sum of periods, the comparison must not hinge on
  // its last bit.
  return disagreeing_s_ > params_.drive_disagreement_s + 0.5 * dt_s;
}

}  // namespace walker::control
