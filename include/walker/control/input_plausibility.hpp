#pragma once
// Is what the sensors say physically possible? (issue 22; docs/supervisor.md, "Implausible
// inputs"). Two checks of one input against what the walker can do or against another sensor,
// pure and allocation-free; the control cycle runs them every period.
//
// The camera's pose (PosePlausibility). A tracker that re-localises wrongly can put the walker
// 0.5 m or 90° from where it was one sample before; the walker cannot move like that. Between
// two samples received Δt apart it moves at most v_max·Δt and turns at most ω_max·Δt, so
//
//   |(x, y)_new − (x, y)_ref| ≤ pose_max_speed_mps · Δt + pose_margin_m
//   |wrap(θ_new − θ_ref)|     ≤ pose_max_rate_rps  · Δt + pose_margin_rad    (wrap to (−π, π])
//
// with ref the last pose accepted and Δt at most supervisor.pose_timeout_s (a reference is
// never trusted longer: the bound does not grow beyond what the walker can do within the
// timeout, so a jump that persists is never waited into plausibility). The margins cover the
// camera's noise and the jitter of the receipt times. A pose beyond the bound is refused and
// counted: the cycle keeps the last plausible one, whose age grows, so a jump that persists
// ends in the pose timeout (SAFE_STOP, `robot pose (camera) timeout`) pose_timeout_s later,
// and a jump of one sample is only counted. The first pose after the start, and the first after
// the cycle reported the pose stale (forget(); not while SAFE_STOP is latched: the walker
// brakes on its wheels' odometry rather than on a camera just caught jumping), is accepted
// unjudged — the walker may have moved while the camera was away.
//
// The drives' feedback against the camera (DriveAgreement). The rim speeds the drives report
// must be those the camera's body velocity implies, r̂ = Bᵀ(θ) K(θ) ξ (the robot model's inverse
// kinematics, SPEC §3). A drive whose feedback froze, or reports a wrong scale, disagrees:
// max_i |r_i − r̂_i| above drive_tolerance_mps for longer than drive_disagreement_s is a fault
// (SAFE_STOP, `drive feedback disagrees with the camera`). The camera is the independent
// witness (its own sensor, its own link); a feedback that merely holds a value is not judged
// by itself, because a drive at a steady speed legitimately reports the same value for a while.
#include <cstdint>
#include <string>

#include "walker/model/types.hpp"

namespace walker::control {

struct PlausibilityParams {
  // The defaults: mpc.max_velocity (1 m/s, 1 rad/s) plus mpc.max_slack (1): the fastest the
  // controller may ever ask for. Validated against mpc.max_velocity by the configuration.
  double pose_max_speed_mps = 2.0;
  double pose_max_rate_rps = 2.0;
  double pose_margin_m = 0.05;   // the camera's noise (2 mm) and 10 ms of receipt jitter, ×10
  double pose_margin_rad = 0.1;  // 5.7°
  // Omniwheels slip; the camera lags its link. 0.1 m/s is a fifth of the walking speed and
  // ten times what the simulated walker's model mismatch and noise give (docs/supervisor.md).
  double drive_tolerance_mps = 0.1;
  double drive_disagreement_s = 0.2;
  /// Empty when usable, else the first problem naming the field.
  std::string validate() const;
};

/// The bound of a pose step over `dt_s` (≥ 0): metres and radians.
double posePositionBound(const PlausibilityParams& p, double dt_s) noexcept;
double poseHeadingBound(const PlausibilityParams& p, double dt_s) noexcept;

class PosePlausibility {
 public:
  /// Throws std::invalid_argument naming the field for invalid parameters.
  explicit PosePlausibility(const PlausibilityParams& params);

  /// A new camera pose received at `t_ns`: true when plausible (it becomes the reference),
  /// false when refused (counted; the reference stays). `max_dt_s`: pose_timeout_s.
  bool accept(const Vec3& pose, std::int64_t t_ns, double max_dt_s) noexcept;
  /// The pose went stale: the next one is accepted unjudged.
  void forget() noexcept { have_reference_ = false; }

  std::uint64_t refused() const noexcept { return refused_; }

 private:
  PlausibilityParams params_;
  bool have_reference_ = false;
  Vec3 reference_ = Vec3::Zero();
  std::int64_t reference_ns_ = 0;
  std::uint64_t refused_ = 0;
};

class DriveAgreement {
 public:
  /// Throws std::invalid_argument naming the field for invalid parameters.
  explicit DriveAgreement(const PlausibilityParams& params);

  /// One period: the rim speeds reported and those the camera implies. `judged` false (either
  /// input stale or not finite: their own timeouts act) restarts the time. True while the
  /// disagreement has lasted longer than drive_disagreement_s.
  bool update(const Vec4& reported, const Vec4& implied, bool judged, double dt_s) noexcept;
  void reset() noexcept { disagreeing_s_ = 0.0; }

  double disagreementMps() const noexcept { return last_; }  // of the last judged period

 private:
  PlausibilityParams params_;
  double disagreeing_s_ = 0.0;
  double last_ = 0.0;
};

}  // namespace walker::control
