#pragma once
// Velocity-tracking model predictive controller (paper 000 §2.3, eq. 19–33; SPEC §6).
//
// Each cycle, about the reference (ξ_r(k), θ(k)):
//   Ã = I + TĀ, B̃ = TB̄                                               (eq. 24–26)
//   η(k) = [ξ(k) − ξ_r(k); u(k−1) − u_r(k)],  η(k+1) = Pη + QΔu          (eq. 28)
//   Φ = Ψη + ΘΔU + Γ,  Θ's blocks CP^sQ = Σ_{l≤s} Ã^l B̃                  (eq. 29)
//   min ½ζᵀHζ + gᵀζ,  ζ = [ΔU; ε],  H = 2·blkdiag(ΘᵀD̄Θ + R̄, ρ)           (eq. 30–31)
//   s.t. |Δu| ≤ Δf_max·T,  |u(k−1) + Σ_{l≤j}Δu_l| ≤ f_max,  0 ≤ ε ≤ ε_max,
//        |ξ_r(k+i) + Φ_i| ≤ v_max + ε  (the slack softens only the speed limit)
//   u(k) = u(k−1) + Δu*(k)                                                (eq. 33)
//
// Γ is the one addition to the paper: u_r changes along the horizon (u_r(k+i) realises the
// reference's own acceleration), so ũ = u − u_r drifts by −(u_r(k+i+1) − u_r(k+i)) per step
// even with ΔU = 0. Γ carries that known drift into the prediction; with a constant reference
// it is zero and Φ is exactly eq. 29.
//
// Reference. With an empty ControllerInput::velocity_horizon (TRACK, ACTIVE's stand-in) it
// evaluates ξ_r(k+i) = ẋ_d(t+iT) + K_p(x_d(t+iT) − x̂(k+i)) along the horizon, with the position
// error predicted to decay as the reference makes it decay, x_d − x̂ = e(k)·exp(−K_p iT). With a
// velocity horizon in the input (FALL_GUARD: the patient's predicted velocity; a controlled
// stop: a deceleration ramp) it follows that: exactly referenceLength() = N_p + 1 finite
// samples ξ_r(k) … ξ_r(k+N_p), else the input is invalid. The horizon is part of the cycle's
// input, never state carried over from an earlier cycle (stale inputs are never used
// silently, SPEC §8).
//
// Failure: when the QP is anything but optimal the controller holds u(k−1) and reports
// ControlStatus::kSolverFailed; non-finite inputs ramp the forces towards zero
// (kInvalidInput), as every controller does. update() allocates nothing.
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "walker/control/force_limits.hpp"
#include "walker/control/wheel_controller.hpp"
#include "walker/model/robot_model.hpp"
#include "walker/path/path.hpp"
#include "walker/qp/active_set_qp.hpp"

namespace walker::control {

/// Compile-time capacity: N_p ≤ 60 and N_c ≤ 40 fill the walker's QP capacity exactly
/// (4·40 + 1 = 161 variables, 4·40 + 6·60 = 520 rows).
inline constexpr int kMpcMaxPredictionHorizon = 60;
inline constexpr int kMpcMaxControlHorizon = 40;
static_assert(4 * kMpcMaxControlHorizon + 1 == qp::kWalkerMaxVariables);
static_assert(4 * kMpcMaxControlHorizon + 6 * kMpcMaxPredictionHorizon ==
              qp::kWalkerMaxConstraints);

struct MpcParams {
  int prediction_horizon = 30;                   // N_p (steps of the loop period)
  int control_horizon = 10;                      // N_c ≤ N_p; Δu = 0 afterwards
  Vec3 velocity_weight = Vec3::Constant(1.0e4);  // D: (m/s)⁻², (m/s)⁻², (rad/s)⁻²
  double force_rate_weight = 1.0;                // R per wheel: N⁻² per step
  double slack_weight = 1.0e9;                   // ρ: makes ε a last resort (docs/qp.md)
  double max_slack = 1.0;                        // ε_max (m/s, rad/s)
  Vec3 max_velocity = Vec3::Constant(1.0);       // v_max: m/s, m/s, rad/s
  Vec3 kp = Vec3::Constant(1.0);                 // 1/s, position error → velocity reference
  int max_iterations = 200;                      // QP working-set changes per cycle
  bool warm_start = true;                        // start from the shifted previous working set
  /// Empty when usable, else the first problem naming the field.
  std::string validate() const;
};

/// What the last update() did (telemetry, tests, benchmarks).
struct MpcDiagnostics {
  qp::QpResult qp;                         // status, iterations, objective, KKT residual
  double slack = 0.0;                      // ε* (how far the speed limit was softened)
  Vec3 predicted_velocity = Vec3::Zero();  // ξ_r(k+1) + Φ₁: the planned velocity
  bool solved = false;                     // false: no QP was solved (invalid input)
};

/// Sees every QP the controller solves, off the real-time contract (a dump is I/O): only
/// non-real-time runs (the simulator, tests, benchmarks) install one.
class MpcQpObserver {
 public:
  virtual ~MpcQpObserver() = default;
  virtual void onQp(const qp::QpView& problem, std::span<const qp::ActiveConstraint> warm_start,
                    const qp::QpResult& result, const qp::ConstVectorMap& solution) = 0;
};

class MpcController final : public WheelController {
 public:
  /// Throws std::invalid_argument naming the field when `params` or `limits` are unusable.
  /// Allocates the QP storage (~1.6 MB) here, never later.
  MpcController(const model::RobotModel& model, const MpcParams& params, const ForceLimits& limits);
  ~MpcController() override;
  MpcController(const MpcController&) = delete;
  MpcController& operator=(const MpcController&) = delete;

  ControllerOutput update(const ControllerInput& in) noexcept override;
  void reset(const Vec4& applied_force) noexcept override;
  const char* name() const noexcept override { return "mpc"; }

  /// The path the reference is evaluated on when the input brings no velocity horizon (not
  /// owned; must outlive the controller). Without one the horizon is extrapolated from
  /// ControllerInput::desired (pose, velocity, acceleration).
  void setPath(const path::Path* path) noexcept { path_ = path; }
  /// Samples a ControllerInput::velocity_horizon must hold: N_p + 1.
  int referenceLength() const noexcept { return np_ + 1; }

  const MpcDiagnostics& diagnostics() const noexcept { return diag_; }
  const MpcParams& params() const noexcept { return params_; }
  int variables() const noexcept { return nv_; }
  int constraints() const noexcept { return nc_rows_; }
  void setQpObserver(MpcQpObserver* observer) noexcept { observer_ = observer; }
  /// Fault injection (`walkerctl inject qp-failure N`, docs/daemon.md): the next `solves`
  /// solves are treated as failed (status kMaxIterations, as if the iteration cap was hit), so
  /// that everything after the solver — the held force, the supervisor's failure streak — is
  /// the real handling. Replaces what was still pending. Allocation-free.
  void failNextSolves(std::uint32_t solves) noexcept { failures_pending_ = solves; }
  /// Solves failed by injection so far.
  std::uint64_t injectedFailures() const noexcept { return failures_injected_; }
  /// The solver, its QP of the last update() and the (shifted) warm start it began from.
  const qp::WalkerQp& solver() const noexcept { return *solver_; }
  qp::QpView lastQp() const noexcept { return problem_->view(); }
  std::span<const qp::ActiveConstraint> lastWarmStart() const noexcept {
    return {shifted_.data(), static_cast<std::size_t>(shifted_count_)};
  }

 private:
  bool buildReference(const ControllerInput& in) noexcept;
  void buildQp(const ControllerInput& in) noexcept;
  void shiftWarmStart() noexcept;
  ControllerOutput invalid(double dt) noexcept;

  const model::RobotModel& model_;
  MpcParams params_;
  ForceLimits limits_;
  int np_;
  int nc_;
  int nv_;       // 4·N_c + 1
  int nc_rows_;  // 4·N_c + 6·N_p
  const path::Path* path_ = nullptr;

  std::unique_ptr<qp::WalkerQpProblem> problem_;
  std::unique_ptr<qp::WalkerQp> solver_;
  std::array<Vec3, kMpcMaxPredictionHorizon + 1> ref_{};   // ξ_r(k+i), i = 0..N_p
  std::array<Vec4, kMpcMaxPredictionHorizon> ur_{};        // u_r(k+i), i = 0..N_p−1
  std::array<Mat34, kMpcMaxPredictionHorizon> g_{};        // CP^sQ = Σ_{l≤s} Ã^l B̃
  std::array<Mat34, kMpcMaxPredictionHorizon> dg_{};       // D·CP^sQ
  std::array<Vec3, kMpcMaxPredictionHorizon + 1> free_{};  // Φ₀: prediction with ΔU = 0
  std::array<qp::ActiveConstraint, qp::kWalkerMaxVariables> shifted_{};
  int shifted_count_ = 0;
  Vec4 last_ = Vec4::Zero();
  MpcDiagnostics diag_;
  MpcQpObserver* observer_ = nullptr;
  std::uint32_t failures_pending_ = 0;
  std::uint64_t failures_injected_ = 0;
};

}  // namespace walker::control
