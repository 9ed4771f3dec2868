#include "walker/control/tracking_controller.hpp"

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
  const bool finite = in.pose.allFinite() && in.velocity.allFinite() &&
                      in.desired.pose.allFinite() && in.desired.velocity.allFinite() &&
                      in.desired.acceleration.allFinite() && std::isfinite(in.dt_s);
  if (!finite) {
    last_ = limitForce(Vec4::Zero(), last_, limits_, std::isfinite(in.dt_s) ? in.dt_s : 0.0);
    return {last_, ControlStatus::kInvalidInput};
  }
  const double theta = in.pose.z();
  const Vec3 xi_r = trackingVelocityReference(in.desired, in.pose, gains_.kp);
  const Vec3 accel = in.desired.acceleration + gains_.kv.cwiseProduct(xi_r - in.velocity);
  // The inverse dynamics at the measured velocity is the reference input of eq. 20 with the
  // commanded acceleration: u = B⁺M₀K(a − c(ξ, θ)).
  const Vec4 u = model_.referenceInput(in.velocity, accel, theta);
  last_ = limitForce(u, last_, limits_, in.dt_s);
  return {last_, ControlStatus::kOk};
}

}  // namespace walker::control
