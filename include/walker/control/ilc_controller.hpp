#pragma once
// Active-training controller (SPEC §7, paper 001 §2–3): the velocity decision sets the pace the
// patient leads with, and a finite-time ("each step time-limited") iterative learning controller
// tracks it, learning over repetitions of the same training path what the model leaves out.
//
// Tracking errors and the auxiliary variable (eq. 8–9):
//   e₁ = x − x_d,  e₂ = ẋ − V,  z = e₂ − φ(e₁),  φ(e) = −R₁ sig(e)^ϖ,  sig(e)^ϖ = sign(e)|e|^ϖ
// with V the decided velocity (velocity_decision.hpp). The control of repetition k (eq. 10):
//   u_k = B⁺(θ) M_a ( ẍ_d + φ̇(e₁) − e₁ − η̂_k − σ e₁(0)ᵀe₁(0) z/‖z‖² − R₂ sig(z)^ϖ − ω z/‖z‖ )
//   η̂_k(t) = η̂_{k−1}(t) + ϑ z_k(t),   η̂_{−1} = 0,   σ = eᵗ
// where M_a is the nominal mass matrix M₀ and B⁺ the minimum-norm right inverse: the COG offset,
// the wheel friction and the patient-led velocity's departures from ẍ_d are the "offset" η of
// eq. 2 that η̂ learns.
//
// What this implementation changes, and why (each choice is also at its line in the .cpp):
//  * The learning law's sign. The paper prints η̂_k = η̂_{k−1} − ϑz_k; with its error system
//    (eq. 9, +η) and the −η̂ in eq. 10 that is positive feedback across repetitions, and the
//    composite energy of eq. 16 decreases (eq. 17) only for +ϑz_k (derivation in
//    docs/active_training.md; the printed sign diverges in the simulator).
//  * z/‖z‖ → z/(‖z‖ + δ_z) and z/‖z‖² → z/(‖z‖² + δ_z²) (SPEC §7): both are singular at z = 0
//    and, in a sampled loop, a switching term of amplitude ω chatters at the sample rate.
//  * σ = min(eᵗ, σ_max) (SPEC §7): eᵗ is unbounded over a repetition.
//  * sig(e)^ϖ → e (e² + δ²)^{(ϖ−1)/2}: φ̇ contains |e|^{ϖ−1}, which is infinite at e = 0 (a
//    robot on the path, e₁(0) = 0); the smooth form equals sig(e)^ϖ for |e| ≫ δ and has the
//    finite slope δ^{ϖ−1} at 0, so φ and φ̇ are bounded and nothing divides by zero.
//  * η̂ is projected onto |η̂ᵢ| ≤ η_max (the paper: η is bounded "by its physical meaning"), and
//    is not learned at samples where the wheel forces had to be scaled to their limits: the
//    paper has no saturation, and a learning law that integrates the error the saturated wheels
//    cannot remove winds up repetition after repetition.
//  * Saturation scales all four forces by one factor (rate first, then magnitude) so that the
//    direction of the commanded acceleration survives; limitForce() is the final guarantee.
//
// What it keeps although the paper's proof does not cover it: eq. 9 writes ė₁ = z + φ(e₁), but
// with eq. 8 ė₁ = z + φ(e₁) + (V − ẋ_d). Driving z to zero then holds e₁ where φ(e₁) = ẋ_d − V
// (heldPositionError()), so Theorem 1's e₁ → 0 needs V = ẋ_d; the decision's ±τ_v band leaves a
// few millimetres no learning removes. `track_decided_velocity = false` takes e₂ against ẋ_d,
// which makes eq. 9 exact (measured both ways in docs/active_training.md).
//
// A non-finite measurement or reference faults the controller: the command ramps to zero force
// at the rate limit (status kInvalidInput), nothing is learned, and the fault is latched until
// reset() (the supervisor's operator command, SAFE_STOP once it exists); the repetition's
// learning is then discarded by finishRepetition(), never trusted.
//
// η̂ lives in a fixed-size array over the repetition's samples (one per loop period), inside the
// object; update() allocates nothing.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "walker/control/force_limits.hpp"
#include "walker/control/velocity_decision.hpp"
#include "walker/control/walking_velocity_filter.hpp"
#include "walker/control/wheel_controller.hpp"
#include "walker/model/robot_model.hpp"

namespace walker::control {

/// Compile-time capacity of the learning memory: 120 s at 100 Hz.
inline constexpr std::size_t kIlcMaxSamples = 12000;

/// sig(e)^ϖ regularised: e (e² + δ²)^{(ϖ−1)/2}, and its derivative (e² + δ²)^{(ϖ−3)/2}(δ² + ϖe²).
double smoothSig(double e, double varpi, double delta) noexcept;
double smoothSigSlope(double e, double varpi, double delta) noexcept;
/// The e with smoothSig(e, ϖ, δ) = y (smoothSig is odd and strictly increasing).
double smoothSigInverse(double y, double varpi, double delta) noexcept;

/// Gains of eq. 10. ϖ and ϑ are paper 001 Table 1's; R₁, R₂ and ω are not: Table 1's
/// (R₁ = diag(35, 45, 24), R₂ = diag(3.8, 5, 7), ω = 25) ask a 118 kg walker for 35 m/s per
/// metre of error and 25 m/s² of switching, keep its 60 N wheels saturated the whole repetition
/// and never converge; without wheel limits they do track, with 1 kN rms of noise-driven wheel
/// force (measured, docs/active_training.md; scenario "active-paper" runs them). The defaults
/// here ask at most the walker's 1 m/s per metre of error and keep the z loop at ≈ 8 1/s, an
/// order below the 100 Hz sample rate.
struct IlcParams {
  double omega = 0.5;             // ω, m/s²: above the bound of η − η̂ that eq. 13 needs
  Vec3 r1 = Vec3(1.0, 1.0, 1.0);  // R₁ (1/s at |e| = 1 m)
  Vec3 r2 = Vec3(1.0, 1.0, 1.0);  // R₂
  double varpi = 0.8;             // ϖ ∈ (0, 1); δ = (1 + ϖ)/2 = 0.9 (Table 1)
  double learning_gain = 6.0;     // ϑ, 1/s (Table 1)
  // Regularisation (see the header comment).
  double delta_e = 0.05;  // δ of sig(e₁)^ϖ, m
  double delta_z = 0.5;   // δ_z of z/‖z‖, z/‖z‖² and sig(z)^ϖ, m/s
  // σ = min(eᵗ, σ_max). Off by default: the term's gain near z = 0 is σ e₁(0)ᵀe₁(0)/δ_z², and
  // the paper's start has e₁(0)ᵀe₁(0) = 5 m², so even σ = e⁰ = 1 is 20 1/s on top of the rest.
  double sigma_max = 0.0;
  Vec3 eta_max = Vec3(1.0, 1.0, 1.0);  // |η̂ᵢ| bound, m/s², m/s², rad/s²
  bool freeze_when_saturated = true;
  double learning_smoothing_s = 0.2;  // width of the zero-phase mean applied to η̂_k (0: none)
  // The velocity e₂ is taken against: the decided V (eq. 8, the default) or the path's ẋ_d —
  // eq. 9 as printed, whose ė₁ = z + φ(e₁) holds only for V = ẋ_d (heldPositionError()). With
  // false the decision still runs and is reported, but the walker learns the prescribed path
  // alone: the ILC measured without the decision's band (docs/active_training.md).
  bool track_decided_velocity = true;
  std::string validate() const;
};

/// The position error e₁ at which the sliding variable z = 0 holds a walker whose velocity
/// reference departs from the path's by `departure` = V − ẋ_d, once ė₁ = 0. Eq. 9 of paper 001
/// writes ė₁ = z + φ(e₁); with eq. 8 (e₂ = ẋ − V) it is ė₁ = z + φ(e₁) + (V − ẋ_d), so z → 0
/// (which is what eq. 10 and the learning drive to zero) leaves φ(e₁) = ẋ_d − V, i.e.
/// e₁ = sig⁻¹((V − ẋ_d)/R₁): Theorem 1's e₁ → 0 needs V = ẋ_d.
Vec3 heldPositionError(const Vec3& departure, const IlcParams& p) noexcept;

struct ActiveTrainingParams {
  IlcParams ilc;
  VelocityDecisionParams decision;
  std::size_t patient_velocity_window = 105;  // samples of the walking-velocity mean (W / T)
  double period_s = 0.01;                     // loop period: one η̂ sample per cycle
  std::size_t samples = 2000;                 // η̂ samples of one repetition (repetition / T)
  std::uint64_t seed = 1;                     // the decision's exploration
  std::string validate() const;
};

/// What active training has learned: persisted after every repetition (src/app/ilc_store).
struct ActiveLearning {
  std::size_t samples = 0;               // of the repetition it was learned on
  std::uint32_t repetitions = 0;         // completed
  std::array<Vec3, kIlcMaxSamples> eta;  // η̂ at t = i T, i < samples
  AxisQTables q{};
  ActiveLearning() { eta.fill(Vec3::Zero()); }
};

class IlcController final : public WheelController {
 public:
  /// Throws std::invalid_argument (naming the key) for invalid parameters, including a
  /// repetition longer than kIlcMaxSamples.
  IlcController(const model::RobotModel& model, const ActiveTrainingParams& params,
                const ForceLimits& limits);

  ControllerOutput update(const ControllerInput& in) noexcept override;
  /// Starts a repetition: clears its state and a latched fault; keeps what was learned.
  void reset(const Vec4& applied_force) noexcept override;
  const char* name() const noexcept override { return "ilc"; }

  /// Ends the repetition: its η̂_k and Q-tables become the memory of the next one. A faulted
  /// repetition is discarded (false) and the memory stays as it was before it.
  bool finishRepetition() noexcept;
  /// Drops the repetition in progress (the simulation under it failed): nothing is learned.
  void abandonRepetition() noexcept;
  const ActiveLearning& learning() const noexcept { return learned_; }
  /// Takes over a learning loaded from a file; empty on success, else why it was refused
  /// (another repetition length, non-finite or out-of-bound values).
  std::string restore(const ActiveLearning& learned);
  /// Back to η̂ = 0 and empty Q-tables.
  void forget() noexcept;

  /// What the last cycle computed, for telemetry and tests.
  struct Cycle {
    std::size_t sample = 0;
    Vec3 patient_velocity = Vec3::Zero();    // the walking-velocity estimate the decision saw
    Vec3 decided_velocity = Vec3::Zero();    // V
    Vec3 velocity_reference = Vec3::Zero();  // what e₂ was taken against: V, or ẋ_d
    Vec3 path_velocity = Vec3::Zero();       // ẋ_d this cycle
    Vec3 e1 = Vec3::Zero();
    Vec3 z = Vec3::Zero();
    Vec3 eta = Vec3::Zero();    // η̂_k used this cycle
    bool saturated = false;     // the forces were scaled down to the force limit
    bool rate_limited = false;  // the change of the forces was scaled to the rate limit
    bool learned = false;       // η̂ was updated at this sample
  };
  const Cycle& lastCycle() const noexcept { return cycle_; }
  const ActiveTrainingParams& params() const noexcept { return params_; }

 private:
  ControllerOutput fault(double dt) noexcept;

  const model::RobotModel& model_;
  ActiveTrainingParams params_;
  ForceLimits limits_;
  VelocityDecision decision_;
  WalkingVelocityFilter filter_;
  ActiveLearning learned_;                    // η̂_{k−1}
  std::array<Vec3, kIlcMaxSamples> current_;  // η̂_k, written during the repetition
  AxisQTables q_at_start_{};
  Vec4 last_ = Vec4::Zero();
  Vec3 e1_start_ = Vec3::Zero();         // e₁(0) of this repetition
  Vec3 prescribed_last_ = Vec3::Zero();  // ẋ_d of the last cycle
  bool started_ = false;
  bool faulted_ = false;
  Cycle cycle_;
};

}  // namespace walker::control
