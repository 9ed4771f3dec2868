#pragma once
// The patient's walking velocity from the IR sensor (active training, paper 001 §2).
//
// The IR sensor sees the trunk, and the trunk does not move at the walking speed: it surges and
// sways with every step (±15 % of the speed at the step frequency, ±2 cm of sway at the stride
// frequency), which per axis is ±0.1–0.15 m/s at 1–2 Hz — five times the velocity decision's
// band τ_v = 0.02 m/s, and faster than Δv per cycle can follow. A walker that followed the raw
// trunk speed would surge with the patient's steps; the decision is given the walking velocity
// instead:
//
//   V̂ = ẋ_d + (1/W) Σ_{last W seconds} (V_IR − ẋ_d)
//
// a mean over one stride (W ≈ 1.05 s at a 1.9 Hz cadence) of what the patient does differently
// from the prescribed velocity ẋ_d. A stride-long mean removes the stride and step harmonics of
// the gait; taking it of the difference from ẋ_d, not of V_IR itself, keeps the prescribed part
// free of the mean's W/2 lag (measured in docs/active_training.md). A patient who walks
// slower or faster than prescribed shows up in V̂ within one window. W = 0 passes V_IR through
// unfiltered (the paper's V_t).
//
// Fixed capacity, running sums (recomputed once per window so rounding cannot accumulate),
// allocation-free.
#include <array>
#include <cstddef>

#include "walker/model/types.hpp"

namespace walker::control {

class WalkingVelocityFilter {
 public:
  static constexpr std::size_t kMaxWindow = 2048;  // samples: 2 s at 1 kHz, 20 s at 100 Hz

  /// `window` samples (0 or 1: pass-through). Throws std::invalid_argument above kMaxWindow.
  explicit WalkingVelocityFilter(std::size_t window);

  /// One sample: the IR velocity and the prescribed velocity of the same instant.
  Vec3 update(const Vec3& measured, const Vec3& prescribed) noexcept;
  void reset() noexcept;
  std::size_t window() const noexcept { return window_; }

 private:
  std::array<Vec3, kMaxWindow> residuals_;
  std::size_t window_;
  std::size_t count_ = 0;  // samples in the window so far (≤ window_)
  std::size_t head_ = 0;   // where the next sample goes
  Vec3 sum_ = Vec3::Zero();
};

}  // namespace walker::control
