#include "walker/sim/plant.hpp"

#include <algorithm>
#include <cmath>

namespace walker::sim {

Plant::Plant(const PlantParams& params, const PlantState& initial)
    : params_(params), model_(params.body), state_(initial) {}

Plant::Derivative Plant::derivative(const Vec3& pose, const Vec3& velocity,
                                    const Vec4& force) const noexcept {
  const double theta = pose.z();
  // Each wheel's rim moves at bᵢᵀ K(θ) Ẋ along its drive axis (the COG velocity projected on
  // the wheel's force direction plus its moment arm times θ̇): viscous friction opposes it.
  const Vec4 rim_speed = model_.B(theta).transpose() * (model_.K(theta) * velocity);
  const Vec4 net = force - params_.friction_ns_per_m * rim_speed;
  return {velocity, model_.acceleration(velocity, net, theta)};
}

Vec3 Plant::acceleration() const noexcept {
  return derivative(state_.pose, state_.velocity, state_.force).velocity_dot;
}

bool Plant::step(const Vec4& command, double dt) noexcept {
  if (!command.allFinite() || !std::isfinite(dt)) return false;
  const double slew = params_.force_rate_limit_nps * dt;
  Vec4 force = command.array().max(state_.force.array() - slew).min(state_.force.array() + slew);
  force = force.cwiseMax(-params_.force_limit_n).cwiseMin(params_.force_limit_n);

  const Vec3& x = state_.pose;
  const Vec3& v = state_.velocity;
  const Derivative k1 = derivative(x, v, force);
  const Derivative k2 =
      derivative(x + 0.5 * dt * k1.pose_dot, v + 0.5 * dt * k1.velocity_dot, force);
  const Derivative k3 =
      derivative(x + 0.5 * dt * k2.pose_dot, v + 0.5 * dt * k2.velocity_dot, force);
  const Derivative k4 = derivative(x + dt * k3.pose_dot, v + dt * k3.velocity_dot, force);
  const Vec3 x_next =
      x + dt / 6.0 * (k1.pose_dot + 2 * k2.pose_dot + 2 * k3.pose_dot + k4.pose_dot);
  const Vec3 v_next =
      v +
      dt / 6.0 * (k1.velocity_dot + 2 * k2.velocity_dot + 2 * k3.velocity_dot + k4.velocity_dot);
  if (!x_next.allFinite() || !v_next.allFinite() || !force.allFinite()) return false;
  state_.pose = x_next;
  state_.velocity = v_next;
  state_.force = force;
  return true;
}

}  // namespace walker::sim
