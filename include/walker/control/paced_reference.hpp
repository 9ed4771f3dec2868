#pragma once
// The walker never drives away from a patient who lags behind it (issue 12): the prescription's
// own clock slows down while the patient lags and stops while he lags far.
//
// A prescription is a function of time, x_d(t). Followed on the wall clock it leaves behind a
// patient who cannot keep its pace (a fatigued one, or docs/active_training.md's patient 20 %
// slower than prescribed). The paced reference follows it on a clock τ of its own:
//
//   τ̇ = ρ,  ρ = clamp((wait_full_m − lag) / (wait_full_m − wait_start_m), 0, 1)
//
// slew-limited to max_rate_change_per_s so that the reference's velocity never steps. The
// reference at time t = now + s of the horizon is x_d(τ + ρ s), its velocity ρ ẋ_d and its
// acceleration ρ² ẍ_d: the same path, at the patient's pace; with ρ = 0 the walker holds its
// place on the path until the patient has caught up. A lag below wait_start_m (normal walking)
// leaves the prescription's timing untouched.
//
// PacedReference is a path::Path over the base path (the MPC evaluates it along its horizon);
// advance() and at() allocate nothing.
#include <string>

#include "walker/path/path.hpp"

namespace walker::control {

struct PacingParams {
  bool enabled = true;
  double wait_start_m = 0.05;  // lag at which the prescription starts to slow
  double wait_full_m = 0.15;   // lag at which it stands still
  double max_rate_change_per_s = 2.0;
  double caution_pace_scale = 0.6;         // CAUTION: the pace at most this
  double caution_rate_change_per_s = 1.0;  // CAUTION: how fast the pace changes, both ways
  double caution_lag_scale = 0.5;          // CAUTION: wait_start_m and wait_full_m scaled
  /// Empty when usable, else the first problem naming the field.
  std::string validate() const;
};

class PacedReference final : public path::Path {
 public:
  /// Throws std::invalid_argument naming the field for unusable parameters.
  explicit PacedReference(const PacingParams& params);

  /// A new reference on `base` (not owned; it must outlive this): τ = 0, ρ = 1.
  void start(const path::Path& base) noexcept;
  /// A cycle at the caller's time `now_s` (0 at the mode's first cycle) with the patient `lag_m`
  /// behind the support point, in CAUTION or not: τ advances by the last pace over the time
  /// since the last cycle, then the pace for the next follows the lag (and CAUTION's cap).
  /// at(now_s) is the base path at that τ.
  void advance(double now_s, double lag_m, bool caution = false) noexcept;

  path::PathSample at(double t_s) const noexcept override;
  double duration() const noexcept override;

  double rate() const noexcept { return rho_; }
  /// The pace is still coming back from a CAUTION (at caution_rate_change_per_s).
  bool recovering() const noexcept { return recovering_; }
  double pathTime() const noexcept { return tau_; }
  const PacingParams& params() const noexcept { return p_; }

 private:
  PacingParams p_;
  const path::Path* base_ = nullptr;
  double tau_ = 0.0;
  double rho_ = 1.0;
  double now_s_ = 0.0;
  bool recovering_ = false;
};

}  // namespace walker::control
