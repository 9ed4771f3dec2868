#pragma once
// The simulated walker body: the full nonlinear model of SPEC §3 integrated with RK4, with what
// a real drive adds and the controller's model does not know: viscous wheel friction, force
// saturation and a slew-rate limit of the drives, and its own (possibly mismatched) parameters.
#include "walker/model/robot_model.hpp"

namespace walker::sim {

struct PlantParams {
  model::RobotParams body;              // the true parameters (may differ from the controller's)
  double friction_ns_per_m = 2.0;       // viscous friction of each wheel along its drive axis
  double force_limit_n = 60.0;          // what the drives can deliver
  double force_rate_limit_nps = 600.0;  // how fast the drives' force can change
};

struct PlantState {
  Vec3 pose = Vec3::Zero();      // X = [x, y, θ]
  Vec3 velocity = Vec3::Zero();  // ξ = Ẋ
  Vec4 force = Vec4::Zero();     // force the drives actually apply
};

class Plant {
 public:
  Plant(const PlantParams& params, const PlantState& initial);

  /// Advances by `dt_s`: the drives slew towards `command` (rate limit, saturation), then one
  /// RK4 step with the applied force held constant. Returns false (state untouched) when the
  /// command or the result is not finite.
  bool step(const Vec4& command, double dt_s) noexcept;

  const PlantState& state() const noexcept { return state_; }
  /// ξ̇ at the current state and applied force, friction included.
  Vec3 acceleration() const noexcept;
  const model::RobotModel& model() const noexcept { return model_; }
  const PlantParams& params() const noexcept { return params_; }

 private:
  struct Derivative {
    Vec3 pose_dot;
    Vec3 velocity_dot;
  };
  Derivative derivative(const Vec3& pose, const Vec3& velocity, const Vec4& force) const noexcept;

  PlantParams params_;
  model::RobotModel model_;
  PlantState state_;
};

}  // namespace walker::sim
