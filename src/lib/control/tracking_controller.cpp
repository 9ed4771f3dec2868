#include "walker/control/tracking_controller.hpp"

#include <algorithm>
#include <cmath>

#include "walker/util/angle.hpp"

namespace walker::control {

const char* toString(ControlStatus s) noexcept {
  switch (s) {
    case ControlStatus::kOk:
      return "ok";
    case ControlStatus::kInvalidInput:
      return "invalid_input";
    case ControlStatus::kSolverFailed:
      return "solver_failed";
  }
  return "unknown";
}

Vec3 trackingVelocityReference(const path::PathSample& desired, const Vec3& pose,
                               const Vec3& kp) noexcept {
  Vec3 err = desired.pose - pose;
  err.z() = util::wrapAngle(err.z());
  return desired.velocity + kp.cwiseProduct(err);
}

TrackingController::TrackingController(const model::RobotModel& model, const TrackingGains& gains,
                                       const ForceLimits& limits)
    : model_(model), gains_(gains), limits_(limits) {}

ControllerOutput TrackingController::update(const ControllerInput& in) noexcept {
  const std::span<const Vec3> h = in.velocity_horizon;
  const bool reference_finite =
      h.empty() ? in.desired.pose.allFinite() && in.desired.velocity.allFinite() &&
                      in.desired.acceleration.allFinite()
                : std::all_of(h.begin(), h.end(), [](const Vec3& v) { return v.allFinite(); });
  const bool finite = in.pose.allFinite() && in.velocity.allFinite() && reference_finite &&
                      std::isfinite(in.dt_s) && in.dt_s > 0.0;
  if (!finite) {
    last_ = limitForce(Vec4::Zero(), last_, limits_, std::isfinite(in.dt_s) ? in.dt_s : 0.0);
    return {last_, ControlStatus::kInvalidInput};
  }
  const double theta = in.pose.z();
  // A velocity horizon is followed by its first sample, with its first step as feedforward.
  const Vec3 xi_r = h.empty() ? trackingVelocityReference(in.desired, in.pose, gains_.kp) : h[0];
  const Vec3 feedforward = h.empty()       ? in.desired.acceleration
                           : h.size() >= 2 ? Vec3((h[1] - h[0]) / in.dt_s)
                                           : Vec3(Vec3::Zero());
  const Vec3 accel = feedforward + gains_.kv.cwiseProduct(xi_r - in.velocity);
  // The inverse dynamics at the measured velocity is the reference input of eq. 20 with the
  // commanded acceleration: u = B⁺M₀K(a − c(ξ, θ)).
  const Vec4 u = model_.referenceInput(in.velocity, accel, theta);
  last_ = limitForce(u, last_, limits_, in.dt_s);
  return {last_, ControlStatus::kOk};
}

}  // namespace walker::control
