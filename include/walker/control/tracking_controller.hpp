#pragma once
// Tracking-only controller: the stand-in for paper 000's comparison controller [29]. It follows
// the prescribed path and knows nothing of the patient, which is exactly why it lets a patient
// with failing legs fall (paper 000 §3.3, Fig. 11–12).
//
//   ξ_r = ẋ_d + K_p (x_d − x)                      position feedback (SPEC §6)
//   a   = ẍ_d + K_v (ξ_r − ξ)                      velocity feedback + feedforward
//   u   = B⁺(θ) M₀ K(θ) (a − c(ξ, θ))             inverse dynamics through B⁺ (eq. 20)
//
// then rate-limited and saturated to the wheel limits.
#include "walker/control/force_limits.hpp"
#include "walker/control/wheel_controller.hpp"
#include "walker/model/robot_model.hpp"

namespace walker::control {

struct TrackingGains {
  Vec3 kp = Vec3::Constant(1.0);  // 1/s, position → velocity reference
  Vec3 kv = Vec3::Constant(4.0);  // 1/s, velocity error → acceleration
};

class TrackingController final : public WheelController {
 public:
  TrackingController(const model::RobotModel& model, const TrackingGains& gains,
                     const ForceLimits& limits);
  ControllerOutput update(const ControllerInput& in) noexcept override;
  void reset(const Vec4& applied_force) noexcept override { last_ = applied_force; }
  const char* name() const noexcept override { return "tracking"; }

 private:
  const model::RobotModel& model_;
  TrackingGains gains_;
  ForceLimits limits_;
  Vec4 last_ = Vec4::Zero();
};

/// Velocity reference of TRACK mode, shared by every controller that follows the path:
/// ξ_r = ẋ_d + K_p (x_d − x), heading error wrapped to (−π, π].
Vec3 trackingVelocityReference(const path::PathSample& desired, const Vec3& pose,
                               const Vec3& kp) noexcept;

}  // namespace walker::control
