#pragma once
// The patient inside the walker: a kinematic walker-follower with a gait, a trunk and a fall.
//
// Walking: the patient tries to stay at the walker's support point (where the hands are on the
// frame): its mean velocity tracks v_support + k_f (p_support − p) with a response lag, an
// acceleration limit and the achievable speed of the moment (incoordination lowers it). On top,
// the gait: forward-speed oscillation at the step frequency (~1.8–2 Hz), mediolateral sway at
// the stride frequency, vertical bounce, and trunk pitch/roll/yaw oscillation, all scaled down
// as the patient slows to a stop.
//
// Trunk: yaw follows the walker's heading (the patient faces the frame); the trunk leans
// forward by a nominal angle and tilts towards the walker when the patient lags behind it (the
// arms are pulled ahead). Falling: once the patient is outside the support radius for longer
// than the recovery time, balance is lost — the trunk pitches over as an inverted pendulum in
// the direction it was tilting, and the impact (|acc| peak) is recorded when it reaches the
// ground. Both instants are ground truth for the fall predictor.
//
// Leading (active training, paper 001): the patient walks a given path by himself — the same
// walking dynamics, gait and trunk, but heading for the path's point instead of the walker's
// support point and facing the path's heading — and the walker has to keep up; at `lead_pace`
// he takes the path's shape at his own speed (0.8: 20 % slower than prescribed). A leading
// patient walks on his own legs: the walker's distance neither tilts his trunk nor makes him
// fall in this model (the displacement is still computed and reported).
#include <cstdint>
#include <limits>
#include <string>

#include <Eigen/Geometry>

#include "walker/model/types.hpp"
#include "walker/sim/incoordination.hpp"

namespace walker::path {
class Path;
}  // namespace walker::path

namespace walker::sim {

struct GaitParams {
  double step_frequency_hz = 1.9;   // cadence at full speed; drawn per run if randomised
  double speed_oscillation = 0.15;  // forward speed modulation, fraction of walking speed
  double lateral_sway_m = 0.02;     // mediolateral trunk sway amplitude (stride frequency)
  double vertical_bounce_m = 0.02;  // vertical trunk motion amplitude (step frequency)
  double pitch_oscillation_rad = 0.035;
  double roll_oscillation_rad = 0.035;
  double yaw_oscillation_rad = 0.05;
  double full_speed_mps = 0.3;  // below it the gait amplitudes shrink to zero
};

struct PatientParams {
  Vec2 support_point_body = Vec2::Zero();  // where the patient stands in the walker frame
  double support_radius_m = 0.25;          // leaving it for longer than recovery_time_s = fall
  double recovery_time_s = 0.5;
  double max_speed_mps = 1.0;
  double max_accel_mps2 = 1.5;
  double follow_gain_per_s = 2.0;  // position correction towards the support point
  double response_time_s = 0.25;   // lag of the walking speed behind the intended speed
  double yaw_gain_per_s = 4.0;     // trunk yaw follows the walker heading
  double lean_rad = 0.09;          // nominal forward trunk lean (~5°)
  double lean_per_m = 1.0;         // extra tilt towards the walker per metre of lag
  double chest_height_m = 1.3;     // feet to chest IMU: the fall pendulum's length
  double impact_angle_rad = 1.4;   // trunk tilt (~80°) at which the chest hits the ground
  bool leading = false;            // walk a path by himself (active training) instead of following
  double lead_pace = 1.0;          // leading: walk the path at this fraction of its timing
  GaitParams gait;
  std::string validate() const;
};

/// The patient's ground truth at one instant (world frame unless stated).
struct PatientState {
  enum class Phase : std::uint8_t { kWalking = 0, kFalling = 1, kFallen = 2 };
  Phase phase = Phase::kWalking;
  Vec2 mean_position = Vec2::Zero();  // pelvis, without gait oscillation
  Vec2 mean_velocity = Vec2::Zero();
  Vec3 trunk_position = Vec3::Zero();  // chest, gait oscillation included (z up)
  Vec3 trunk_velocity = Vec3::Zero();
  Vec3 trunk_acceleration = Vec3::Zero();
  Eigen::Matrix3d trunk_rotation = Eigen::Matrix3d::Identity();  // body (FLU) → world
  Vec3 trunk_rate_body = Vec3::Zero();                           // angular rate, body frame
  double yaw = 0.0;                                              // mean trunk yaw
  double yaw_rate = 0.0;
  double mean_yaw_rate = 0.0;        // yaw rate without the stride's oscillation
  double gait_phase = 0.0;           // stride phase in [0, 1)
  double speed_limit_mps = 0.0;      // achievable speed now
  Vec2 displacement = Vec2::Zero();  // trunk − support point
  double outside_s = 0.0;            // time spent outside the support radius so far
};

struct FallRecord {
  bool fell = false;
  double onset_s = std::numeric_limits<double>::quiet_NaN();   // balance lost
  double impact_s = std::numeric_limits<double>::quiet_NaN();  // chest reaches the ground
};

class Patient {
 public:
  /// Starts standing at the support point of a walker at `walker_pose` moving at `walker_vel`;
  /// a leading patient (params.leading) starts at the start of `lead` instead and walks it.
  /// Throws std::invalid_argument when params.leading is set and `lead` is null. `lead` must
  /// outlive the patient.
  Patient(const PatientParams& params, const IncoordinationEvent& event, const Vec3& walker_pose,
          const Vec3& walker_vel, const path::Path* lead = nullptr);

  /// Advances by dt_s to time t_s (end of the step) given the walker's true pose and velocity.
  void step(double t_s, double dt_s, const Vec3& walker_pose, const Vec3& walker_vel) noexcept;

  const PatientState& state() const noexcept { return state_; }
  const FallRecord& fall() const noexcept { return fall_; }
  const IncoordinationEvent& event() const noexcept { return event_; }
  /// Support point of a walker at `pose` (world).
  Vec2 supportPoint(const Vec3& pose) const noexcept;
  /// Patient velocity as an IR sensor would see it: trunk vx, vy and yaw rate (world).
  Vec3 measuredVelocity() const noexcept;
  /// The walking velocity without the gait's oscillation: mean vx, vy and yaw rate (world);
  /// ground truth for how well the walker keeps pace with the patient.
  Vec3 walkingVelocity() const noexcept;

 private:
  void walk(double t, double dt, const Vec3& walker_pose, const Vec3& walker_vel) noexcept;
  void fallOver(double t, double dt) noexcept;
  void startFall(double t) noexcept;
  void updateRate(const Eigen::Matrix3d& previous, double dt) noexcept;

  PatientParams params_;
  const path::Path* lead_;  // the path a leading patient walks; null while following
  IncoordinationEvent event_;
  PatientState state_;
  FallRecord fall_;
  Vec2 motion_dir_ = Vec2::UnitX();  // direction of walking, kept while standing
  double onset_speed_ = 0.0;         // walking speed when the incoordination began
  // Fall pendulum: tilt angle α from vertical about the feet, in direction fall_dir_.
  Vec2 feet_ = Vec2::Zero();
  Vec2 fall_dir_ = Vec2::UnitX();
  double fall_yaw_ = 0.0;
  double alpha_ = 0.0;
  double alpha_rate_ = 0.0;
  double impact_t_ = 0.0;  // time since impact
  Vec3 impact_velocity_ = Vec3::Zero();
};

}  // namespace walker::sim
