#include "walker/sim/patient.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "walker/path/path.hpp"
#include "walker/util/angle.hpp"

namespace walker::sim {

namespace {
constexpr double kGravity = 9.80665;
constexpr double kPi = std::numbers::pi;
constexpr double kImpactPulse_s = 0.04;  // chest stops within ~40 ms on the ground
constexpr double kFeetStop_s = 0.3;      // the legs stop within ~0.3 s once balance is lost
constexpr double kWalkingSpeed = 0.05;   // below it the patient is standing, not stepping

Vec2 rotate(double a, const Vec2& v) noexcept {
  const double c = std::cos(a);
  const double s = std::sin(a);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

/// Rotation that tilts the body's z axis by |tilt| towards the horizontal body direction `tilt`.
Eigen::Matrix3d tiltRotation(const Vec2& tilt_body) noexcept {
  const double angle = tilt_body.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity();
  const Vec3 axis(-tilt_body.y() / angle, tilt_body.x() / angle, 0.0);
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

Eigen::Matrix3d trunkRotation(double yaw, const Vec2& tilt_world) noexcept {
  return Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix() *
         tiltRotation(rotate(-yaw, tilt_world));
}
}  // namespace

std::string PatientParams::validate() const {
  std::ostringstream s;
  auto positive = [&](const char* name, double v) {
    if (s.str().empty() && !(std::isfinite(v) && v > 0.0))
      s << name << " must be a finite number > 0, got " << v;
  };
  positive("support_radius_m", support_radius_m);
  positive("recovery_time_s", recovery_time_s);
  positive("max_speed_mps", max_speed_mps);
  positive("max_accel_mps2", max_accel_mps2);
  positive("follow_gain_per_s", follow_gain_per_s);
  positive("response_time_s", response_time_s);
  positive("yaw_gain_per_s", yaw_gain_per_s);
  positive("chest_height_m", chest_height_m);
  positive("lead_pace", lead_pace);
  positive("impact_angle_rad", impact_angle_rad);
  positive("gait.step_frequency_hz", gait.step_frequency_hz);
  positive("gait.full_speed_mps", gait.full_speed_mps);
  if (s.str().empty() && !support_point_body.allFinite()) s << "support_point_body must be finite";
  if (s.str().empty() && impact_angle_rad > kPi / 2)
    s << "impact_angle_rad must be <= pi/2, got " << impact_angle_rad;
  return s.str();
}

Patient::Patient(const PatientParams& params, const IncoordinationEvent& event,
                 const Vec3& walker_pose, const Vec3& walker_vel, const path::Path* lead)
    : params_(params), lead_(params.leading ? lead : nullptr), event_(event) {
  if (params.leading && lead == nullptr)
    throw std::invalid_argument("sim.patient.leading: a leading patient needs the path to walk");
  if (lead_ != nullptr) {
    const path::PathSample start = lead_->at(0.0);
    state_.mean_position = start.pose.head<2>();
    state_.mean_velocity = start.velocity.head<2>();
    state_.yaw = start.pose.z();
  } else {
    state_.mean_position = supportPoint(walker_pose);
    state_.mean_velocity = walker_vel.head<2>();
    state_.yaw = walker_pose.z();
  }
  state_.trunk_position << state_.mean_position, params_.chest_height_m;
  state_.trunk_velocity << state_.mean_velocity, 0.0;
  state_.speed_limit_mps = params_.max_speed_mps;
  if (state_.mean_velocity.norm() > kWalkingSpeed) motion_dir_ = state_.mean_velocity.normalized();
  state_.trunk_rotation =
      trunkRotation(state_.yaw, params_.lean_rad * rotate(state_.yaw, Vec2::UnitX()));
}

Vec2 Patient::supportPoint(const Vec3& pose) const noexcept {
  return pose.head<2>() + rotate(pose.z(), params_.support_point_body);
}

Vec3 Patient::measuredVelocity() const noexcept {
  return {state_.trunk_velocity.x(), state_.trunk_velocity.y(), state_.yaw_rate};
}

Vec3 Patient::walkingVelocity() const noexcept {
  return {state_.mean_velocity.x(), state_.mean_velocity.y(), state_.mean_yaw_rate};
}

void Patient::step(double t, double dt, const Vec3& walker_pose, const Vec3& walker_vel) noexcept {
  const Eigen::Matrix3d previous = state_.trunk_rotation;
  switch (state_.phase) {
    case PatientState::Phase::kWalking:
      walk(t, dt, walker_pose, walker_vel);
      break;
    case PatientState::Phase::kFalling:
    case PatientState::Phase::kFallen:
      fallOver(t, dt);
      break;
  }
  state_.displacement = state_.trunk_position.head<2>() - supportPoint(walker_pose);
  updateRate(previous, dt);
}

void Patient::walk(double t, double dt, const Vec3& walker_pose, const Vec3& walker_vel) noexcept {
  const GaitParams& g = params_.gait;
  PatientState& s = state_;

  // Where the hands are and how fast that point moves (rigid-body velocity of the frame).
  const Vec2 support = supportPoint(walker_pose);
  const Vec2 arm = rotate(walker_pose.z(), params_.support_point_body);
  const Vec2 support_vel = walker_vel.head<2>() + walker_vel.z() * Vec2(-arm.y(), arm.x());
  // Where the patient heads for: the support point while following, the path while leading.
  Vec2 target = support;
  Vec2 target_vel = support_vel;
  double target_yaw = walker_pose.z();
  double target_yaw_rate = walker_vel.z();
  if (lead_ != nullptr) {
    const double pace = params_.lead_pace;
    const path::PathSample d = lead_->at(pace * t);
    target = d.pose.head<2>();
    target_vel = pace * d.velocity.head<2>();
    target_yaw = d.pose.z();
    target_yaw_rate = pace * d.velocity.z();
  }

  // Achievable speed: the legs' limit, lowered by incoordination relative to the onset speed.
  double limit = params_.max_speed_mps;
  if (event_.active(t)) {
    if (onset_speed_ == 0.0) onset_speed_ = std::max(s.mean_velocity.norm(), 0.2);
    limit = std::min(limit, event_.speedLimit(t, onset_speed_, params_.max_speed_mps));
  }
  s.speed_limit_mps = limit;

  Vec2 intended = target_vel + params_.follow_gain_per_s * (target - s.mean_position);
  if (intended.norm() > limit) intended *= limit / intended.norm();
  Vec2 accel = (intended - s.mean_velocity) / params_.response_time_s;
  if (accel.norm() > params_.max_accel_mps2) accel *= params_.max_accel_mps2 / accel.norm();
  s.mean_velocity += accel * dt;
  s.mean_position += s.mean_velocity * dt;

  // Gait: amplitudes scale with the walking intensity w; cadence slows a little with speed.
  const double speed = s.mean_velocity.norm();
  if (speed > kWalkingSpeed) motion_dir_ = s.mean_velocity / speed;
  const double w = std::clamp(speed / g.full_speed_mps, 0.0, 1.0);
  const double step_hz = g.step_frequency_hz * (0.75 + 0.25 * w);
  s.gait_phase += 0.5 * step_hz * std::min(1.0, speed / kWalkingSpeed) * dt;
  s.gait_phase -= std::floor(s.gait_phase);
  const double stride_arg = 2.0 * kPi * s.gait_phase;  // one cycle per stride (two steps)
  const double step_arg = 2.0 * stride_arg;            // one cycle per step
  const double w_step = 2.0 * kPi * step_hz;
  const double w_stride = kPi * step_hz;

  const double fwd_amp = g.speed_oscillation * speed / w_step;
  const double lat_amp = g.lateral_sway_m * w;
  const double z_amp = g.vertical_bounce_m * w;
  const Vec2 u = motion_dir_;
  const Vec2 n(-u.y(), u.x());
  const double fwd = fwd_amp * std::sin(step_arg);
  const double lat = lat_amp * std::sin(stride_arg);
  s.trunk_position << s.mean_position + fwd * u + lat * n,
      params_.chest_height_m + z_amp * std::sin(step_arg);
  s.trunk_velocity << s.mean_velocity + fwd_amp * w_step * std::cos(step_arg) * u +
                          lat_amp * w_stride * std::cos(stride_arg) * n,
      z_amp * w_step * std::cos(step_arg);
  s.trunk_acceleration << accel - fwd * w_step * w_step * u - lat * w_stride * w_stride * n,
      -z_amp * w_step * w_step * std::sin(step_arg);

  // Trunk yaw follows the walker heading (or the path's), plus the stride's yaw oscillation.
  const double yaw_mean_rate =
      target_yaw_rate + params_.yaw_gain_per_s * util::wrapAngle(target_yaw - s.yaw);
  s.yaw += yaw_mean_rate * dt;
  s.mean_yaw_rate = yaw_mean_rate;
  const double yaw_osc = g.yaw_oscillation_rad * w * std::cos(stride_arg);
  s.yaw_rate = yaw_mean_rate - g.yaw_oscillation_rad * w * w_stride * std::sin(stride_arg);

  // Trunk tilt: nominal lean + stumble + pitch oscillation forward, roll sway sideways, and a
  // tilt towards the walker as the patient lags behind the support point (not while leading:
  // the patient is then not pulled along by the frame).
  const Vec2 d = s.trunk_position.head<2>() - support;
  const Vec2 pull = lead_ != nullptr ? Vec2(Vec2::Zero()) : Vec2(params_.lean_per_m * d);
  const double yaw = s.yaw + yaw_osc;
  const Vec2 fwd_dir(std::cos(yaw), std::sin(yaw));
  const Vec2 left_dir(-fwd_dir.y(), fwd_dir.x());
  const double pitch =
      params_.lean_rad + event_.stumblePitch(t) + g.pitch_oscillation_rad * w * std::cos(step_arg);
  const Vec2 tilt =
      pitch * fwd_dir + g.roll_oscillation_rad * w * std::sin(stride_arg) * left_dir - pull;
  s.trunk_rotation = trunkRotation(yaw, tilt);

  s.outside_s = d.norm() > params_.support_radius_m ? s.outside_s + dt : 0.0;
  if (s.outside_s > params_.recovery_time_s && lead_ == nullptr) {
    fall_dir_ = tilt.norm() > 1e-9 ? Vec2(tilt.normalized()) : motion_dir_;
    alpha_ = std::max(tilt.norm(), 0.02);
    fall_yaw_ = yaw;
    startFall(t);
  }
}

void Patient::startFall(double t) noexcept {
  state_.phase = PatientState::Phase::kFalling;
  fall_.fell = true;
  fall_.onset_s = t;
  alpha_rate_ = 0.0;
  feet_ = state_.trunk_position.head<2>() - params_.chest_height_m * std::sin(alpha_) * fall_dir_;
}

void Patient::fallOver(double t, double dt) noexcept {
  PatientState& s = state_;
  const double l = params_.chest_height_m;
  if (s.phase == PatientState::Phase::kFalling) {
    // Inverted pendulum about the feet: α̈ = (g / l) sin α, while the legs come to a stop.
    const double alpha_acc = kGravity / l * std::sin(alpha_);
    alpha_rate_ += alpha_acc * dt;
    alpha_ += alpha_rate_ * dt;
    const Vec2 feet_acc = -s.mean_velocity / kFeetStop_s;
    s.mean_velocity += feet_acc * dt;
    feet_ += s.mean_velocity * dt;
    s.mean_position = feet_;
    const double sa = std::sin(alpha_);
    const double ca = std::cos(alpha_);
    s.trunk_position << feet_ + l * sa * fall_dir_, l * ca;
    s.trunk_velocity << s.mean_velocity + l * alpha_rate_ * ca * fall_dir_, -l * alpha_rate_ * sa;
    const double tangential = alpha_acc * ca - alpha_rate_ * alpha_rate_ * sa;
    s.trunk_acceleration << feet_acc + l * tangential * fall_dir_,
        l * (-alpha_acc * sa - alpha_rate_ * alpha_rate_ * ca);
    s.trunk_rotation = trunkRotation(fall_yaw_, alpha_ * fall_dir_);
    s.yaw_rate = 0.0;
    s.mean_yaw_rate = 0.0;
    if (alpha_ >= params_.impact_angle_rad) {
      s.phase = PatientState::Phase::kFallen;
      fall_.impact_s = t;
      impact_velocity_ = s.trunk_velocity;
      impact_t_ = 0.0;
    }
    return;
  }
  // On the ground: the chest decelerates to rest in a short half-sine pulse (the |acc| peak
  // that SisFall-style labelling calls the impact), then lies still.
  impact_t_ += dt;
  s.mean_velocity.setZero();
  if (impact_t_ < kImpactPulse_s) {
    const double x = impact_t_ / kImpactPulse_s;
    s.trunk_acceleration = -impact_velocity_ * (kPi / (2.0 * kImpactPulse_s)) * std::sin(kPi * x);
    s.trunk_velocity = impact_velocity_ * (0.5 + 0.5 * std::cos(kPi * x));
  } else {
    s.trunk_acceleration.setZero();
    s.trunk_velocity.setZero();
  }
  s.trunk_position += s.trunk_velocity * dt;
}

void Patient::updateRate(const Eigen::Matrix3d& previous, double dt) noexcept {
  // R = R_prev exp([ω]× dt): the skew part of R_prevᵀ R over dt, to second order in ω dt.
  const Eigen::Matrix3d d = previous.transpose() * state_.trunk_rotation;
  const Eigen::Matrix3d skew = (d - d.transpose()) / (2.0 * dt);
  state_.trunk_rate_body << skew(2, 1), skew(0, 2), skew(1, 0);
}

}  // namespace walker::sim
