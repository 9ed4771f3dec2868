#pragma once
// When the walker enters FALL_GUARD: the fall predictor's alarm and what else the walker sees of
// a coming fall (issue 12; beyond paper 000, whose only trigger is the LSTM's).
//
// The patient falls in this project's model — and in the paper's scenario — because the walker
// pulls away from him: a patient outside the support region for longer than he can recover loses
// balance. The walker measures both ends of that distance: its own pose and velocity (camera or
// odometry) and the patient's trunk velocity (IR). Their difference, integrated, is the relative
// displacement of the patient from the support point,
//
//   ḋ = v_patient − (v_walker + θ̇ × R(θ) s),   d(0) = 0 when a session starts
//
// (s: the support point in the walker frame). What triggers is the lag: d against the walker's
// direction of motion (all of |d| while it stands) — a patient ahead of the frame, as a leading
// patient in active training is, is no sign of a fall. A leak (displacement_leak_s) would bound
// what a velocity bias of either sensor accumulates, but it also forgets a lag that lasts — a
// fatigued patient held behind by the paced reference for tens of seconds — and the walker would
// then drive away from him: it is off by default (the IR and camera velocities are unbiased; a
// sensor with a known bias needs a leak of some minutes, docs/fall_prevention.md).
// The chest's lean — the fall predictor's tilt channel (the angle between the body's z axis,
// after the mounting rotation, and the low-passed specific force; fall_features.hpp), so that
// walkerctl eval-fall computes it from a recording exactly as the daemon does — and the speed
// gap itself (ḋ against the walker's motion, low-passed: the gait's sideways sway is no sign)
// are further signs, each with its own threshold. Each source
// is enabled on its own (a threshold of 0 disables it); the trigger is active while any enabled
// source is. docs/fall_prevention.md measures each alone and combined.
//
// update() allocates nothing and never throws.
#include <cstdint>
#include <string>

#include "walker/model/types.hpp"

namespace walker::control {

/// Bits of FallTrigger::sources() (and of the telemetry's fall_alarm).
enum FallSource : std::uint8_t {
  kSourceLstm = 1,          // the fall predictor's FALL_PREDICTED
  kSourceDisplacement = 2,  // the patient's estimated lag behind the support point beyond it
  kSourceSpeedGap = 4,      // the patient falling behind the support point faster than that
  kSourceLean = 8,          // the trunk's tilt from vertical beyond its threshold
};

struct FallTriggerParams {
  bool lstm = true;
  double displacement_m = 0.10;      // lag() beyond this (0: off)
  double speed_gap_mps = 0.0;        // 0: off
  double lean_rad = 0.0;             // 0: off
  double displacement_leak_s = 0.0;  // 0: none (see the header's note)
  double speed_gap_filter_s = 0.3;
  double lean_filter_s = 0.1;
  Vec2 support_point_body = Vec2::Zero();  // where the patient stands, walker frame
  /// Empty when usable, else the first problem naming the field.
  std::string validate() const;
};

struct FallTriggerInput {
  double dt_s = 0.01;
  bool lstm_alarm = false;
  bool patient_fresh = false;  // a fresh, finite IR velocity
  Vec3 patient_velocity = Vec3::Zero();
  bool walker_fresh = false;  // a fresh, finite walker pose and velocity
  Vec3 walker_pose = Vec3::Zero();
  Vec3 walker_velocity = Vec3::Zero();
  bool lean_fresh = false;  // a fresh IMU and a finite tilt from the fall predictor
  double lean_rad = 0.0;    // FallPredictor::tilt()
};

class FallTrigger {
 public:
  /// Throws std::invalid_argument naming the field for unusable parameters.
  explicit FallTrigger(const FallTriggerParams& params);

  /// One cycle; returns sources(). Without fresh velocities of both the displacement holds (it
  /// is not integrated from stale values).
  std::uint8_t update(const FallTriggerInput& in) noexcept;
  /// A session starts: the patient stands at the support point.
  void reset() noexcept;

  std::uint8_t sources() const noexcept { return sources_; }
  bool active() const noexcept { return sources_ != 0; }
  /// The estimate of patient − support point (world frame).
  const Vec2& displacement() const noexcept { return d_; }
  /// How far the patient is behind the support point along the walker's motion (m, ≥ 0); the
  /// whole distance when the walker stands.
  double lag() const noexcept { return lag_; }
  /// How fast the patient falls behind along the walker's motion, low-passed (m/s, ≥ 0).
  double speedGap() const noexcept { return gap_; }
  double lean() const noexcept { return lean_; }
  const FallTriggerParams& params() const noexcept { return p_; }

 private:
  FallTriggerParams p_;
  Vec2 d_ = Vec2::Zero();
  double lag_ = 0.0;
  double gap_ = 0.0;
  double lean_ = 0.0;
  bool lean_valid_ = false;
  std::uint8_t sources_ = 0;
};

}  // namespace walker::control
