#pragma once
// Velocity decision of active training (paper 001 §2, eq. 3–6; SPEC §7). In active training the
// patient leads: per axis (x, y, θ), the walker compares its velocity set-point v with the
// patient's velocity V and learns by SARSA whether to speed up, keep or slow down.
//
//   states  (eq. 3)  s₁: v < V − τ_v     s₂: |v − V| ≤ τ_v     s₃: v > V + τ_v
//   actions (eq. 4)  a₁: v += Δv         a₂: v kept           a₃: v −= Δv
//   reward  (eq. 5)  R = 100 if |v − V| ≤ τ_v, else −1000 |v − V|
//   update  (eq. 6)  Q(S, A) += α [R + γ Q(S′, A′) − Q(S, A)]
//
// ε-greedy with the paper's ε as the probability of the greedy action: with probability ε the
// action of the largest Q in the row of S (ties broken at random), otherwise one of the three
// actions uniformly at random. R is the reward of the state the previous action led to.
//
// The paper's step 4 repeats the decision "until |ΔV| ≤ τ": with `hold_when_matched` (default)
// s₂ ends a decision episode — the set-point is held, unexplored, while the walker is in step
// with the patient, and the last action is updated towards R with no successor (a terminal
// state). Without it s₂ is an ordinary state and the walk keeps exploring inside the band, which
// jitters the set-point by Δv a third of the time (measured in docs/active_training.md).
//
// With `follow_prescription` the set-point also moves with the therapist's prescribed velocity:
// v_{t+1} = v_t + ẋ_d(t+1) − ẋ_d(t) ± Δv, so SARSA decides the patient's departure from the
// prescription rather than all of his speed. Plain eq. 4 (false) must win every m/s of a start
// from rest Δv at a time; while the patient accelerates faster than the expected drift of the
// ε-greedy walk (ε Δv per cycle), the gap grows for whole seconds, every Q of the state turns
// to −1000|ΔV|/(1 − γ), and comparing Q values updated at different gaps makes the greedy action
// cycle through all three — the set-point stalls (measured in docs/active_training.md).
//
// Everything is fixed-size (three 3×3 Q-tables) and seeded; decide() allocates nothing.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "walker/model/types.hpp"
#include "walker/util/rng.hpp"

namespace walker::control {

enum class SpeedState : std::uint8_t { kSlower = 0, kMatched = 1, kFaster = 2 };   // s₁ s₂ s₃
enum class SpeedAction : std::uint8_t { kSpeedUp = 0, kKeep = 1, kSlowDown = 2 };  // a₁ a₂ a₃

inline constexpr std::size_t kSpeedStates = 3;
inline constexpr std::size_t kSpeedActions = 3;
/// Q(s, a) of one axis, indexed [state][action].
using QTable = std::array<std::array<double, kSpeedActions>, kSpeedStates>;
using AxisQTables = std::array<QTable, kDof>;

/// eq. 3, with the band |v − V| ≤ τ (SPEC §7) for the paper's "v = V".
SpeedState classifySpeed(double v, double patient_v, double tolerance) noexcept;
/// eq. 5.
double speedReward(double v, double patient_v, double tolerance) noexcept;

struct VelocityDecisionParams {
  double learning_rate = 0.55;            // α (paper 001 §4)
  double discount = 0.85;                 // γ
  double greedy_probability = 0.67;       // ε: probability of the greedy action
  Vec3 step = Vec3::Constant(0.01);       // Δv per decision: m/s, m/s, rad/s (SPEC §7)
  Vec3 tolerance = Vec3::Constant(0.02);  // τ_v
  Vec3 limit = Vec3(1.5, 1.5, 1.0);       // |v| never exceeds this, whatever the sensor says
  bool hold_when_matched = true;          // paper step 4: s₂ ends the episode
  bool follow_prescription = true;        // v also moves with the prescribed velocity
  std::string validate() const;
};

class VelocityDecision {
 public:
  /// Throws std::invalid_argument (naming the field) for invalid parameters.
  VelocityDecision(const VelocityDecisionParams& params, std::uint64_t seed);

  /// One decision per axis from the patient's velocity V; returns the set-point v for the next
  /// cycle. `prescribed_change` is ẋ_d(t+1) − ẋ_d(t), added when follow_prescription is set.
  /// A non-finite input changes nothing (no step, no learning) and returns the current v.
  const Vec3& decide(const Vec3& patient_velocity,
                     const Vec3& prescribed_change = Vec3::Zero()) noexcept;
  /// Starts a new episode at set-point `v0` (a new repetition); the Q-tables are kept.
  void restart(const Vec3& v0) noexcept;
  /// Replaces the exploration's random stream (one per repetition, so that a run resumed from a
  /// learning file explores exactly as an uninterrupted one would have).
  void reseed(const util::Rng& rng) noexcept { rng_ = rng; }

  const Vec3& velocity() const noexcept { return v_; }
  const AxisQTables& q() const noexcept { return q_; }
  /// Restores learned Q-tables (from a learning file); non-finite entries are refused (false).
  bool setQ(const AxisQTables& q) noexcept;
  /// Actions taken at random (the 1 − ε branch) since construction.
  std::uint64_t explorations() const noexcept { return explorations_; }
  const VelocityDecisionParams& params() const noexcept { return params_; }

 private:
  SpeedAction choose(const QTable& q, SpeedState s) noexcept;

  VelocityDecisionParams params_;
  util::Rng rng_;
  AxisQTables q_{};
  Vec3 v_ = Vec3::Zero();
  std::array<bool, kDof> pending_{};  // an (S, A) awaits its reward
  std::array<SpeedState, kDof> last_state_{};
  std::array<SpeedAction, kDof> last_action_{};
  std::uint64_t explorations_ = 0;
};

}  // namespace walker::control
