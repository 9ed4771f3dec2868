#include "walker/control/mpc_controller.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/LU>

#include "walker/control/tracking_controller.hpp"
#include "walker/util/angle.hpp"

namespace walker::control {

namespace {

bool finitePositive(const Vec3& v) {
  return v.allFinite() && (v.array() > 0.0).all();
}

// Row layout of the QP (the warm-start shift relies on it):
//   variables   ζ = [Δu(k) … Δu(k+N_c−1) (4 each); ε]
//   rows 0 … 4N_c−1             u(k−1) + Σ_{l≤j} Δu_l of stage j, wheel w: row 4j + w
//   rows 4N_c + 6(i−1) + 2c     ξ_r,c + Φ_{i,c} − ε ≤ v_max,c         (upper)
//   rows 4N_c + 6(i−1) + 2c + 1 ξ_r,c + Φ_{i,c} + ε ≥ −v_max,c        (lower)
constexpr int kSpeedRowsPerStep = 6;

}  // namespace

std::string MpcParams::validate() const {
  std::ostringstream s;
  if (prediction_horizon < 1 || prediction_horizon > kMpcMaxPredictionHorizon)
    s << "prediction_horizon must be in [1, " << kMpcMaxPredictionHorizon << "], got "
      << prediction_horizon;
  else if (control_horizon < 1 || control_horizon > kMpcMaxControlHorizon ||
           control_horizon > prediction_horizon)
    s << "control_horizon must be in [1, min(prediction_horizon, " << kMpcMaxControlHorizon
      << ")], got " << control_horizon;
  else if (!finitePositive(velocity_weight))
    s << "velocity_weight must be finite and > 0";
  else if (!std::isfinite(force_rate_weight) || force_rate_weight <= 0.0)
    s << "force_rate_weight must be a finite number > 0, got " << force_rate_weight;
  else if (!std::isfinite(slack_weight) || slack_weight <= 0.0)
    s << "slack_weight must be a finite number > 0, got " << slack_weight;
  else if (!std::isfinite(max_slack) || max_slack < 0.0)
    s << "max_slack must be a finite number >= 0, got " << max_slack;
  else if (!finitePositive(max_velocity))
    s << "max_velocity must be finite and > 0";
  else if (!kp.allFinite() || (kp.array() < 0.0).any())
    s << "kp must be finite and >= 0";
  else if (max_iterations < 1 || max_iterations > 100000)
    s << "max_iterations must be in [1, 100000], got " << max_iterations;
  return s.str();
}

MpcController::MpcController(const model::RobotModel& model, const MpcParams& params,
                             const ForceLimits& limits)
    : model_(model),
      params_(params),
      limits_(limits),
      np_(params.prediction_horizon),
      nc_(params.control_horizon),
      nv_(4 * params.control_horizon + 1),
      nc_rows_(4 * params.control_horizon + kSpeedRowsPerStep * params.prediction_horizon) {
  if (auto e = params.validate(); !e.empty()) throw std::invalid_argument("mpc." + e);
  if (auto e = limits.validate(); !e.empty()) throw std::invalid_argument("limits." + e);
  problem_ = std::make_unique<qp::WalkerQpProblem>();
  solver_ = std::make_unique<qp::WalkerQp>();
  problem_->resize(nv_, nc_rows_);
  // The structure that never changes: zeros, the cumulative-sum rows of u, the ε column.
  problem_->H().setZero();
  qp::MatrixMap a = problem_->A();
  a.setZero();
  for (int j = 0; j < nc_; ++j)
    for (int w = 0; w < 4; ++w)
      for (int l = 0; l <= j; ++l)
        a(4 * j + w, 4 * l + w) = 1.0;
  for (int i = 0; i < np_; ++i)
    for (int c = 0; c < 3; ++c) {
      const int row = 4 * nc_ + kSpeedRowsPerStep * i + 2 * c;
      a(row, nv_ - 1) = -1.0;
      a(row + 1, nv_ - 1) = 1.0;
    }
  problem_->g().setZero();
}

MpcController::~MpcController() = default;

void MpcController::reset(const Vec4& applied_force) noexcept {
  last_ = applied_force;
  solver_->clearWarmStart();
  diag_ = {};
}

ControllerOutput MpcController::invalid(double dt) noexcept {
  last_ = limitForce(Vec4::Zero(), last_, limits_, std::isfinite(dt) && dt > 0.0 ? dt : 0.0);
  solver_->clearWarmStart();
  diag_ = {};
  return {last_, ControlStatus::kInvalidInput};
}

bool MpcController::buildReference(const ControllerInput& in) noexcept {
  if (!in.velocity_horizon.empty()) {  // a velocity to follow: FALL_GUARD, a controlled stop
    if (static_cast<int>(in.velocity_horizon.size()) != np_ + 1) return false;
    for (int i = 0; i <= np_; ++i) {
      ref_[i] = in.velocity_horizon[static_cast<std::size_t>(i)];
      if (!ref_[i].allFinite()) return false;
    }
    return true;
  }
  const double T = in.dt_s;
  // The error the reference feedback removes, predicted to decay as ė = −K_p e.
  Vec3 e0 = in.desired.pose - in.pose;
  e0.z() = util::wrapAngle(e0.z());
  for (int i = 0; i <= np_; ++i) {
    const double s = i * T;
    path::PathSample d;
    if (path_ != nullptr) {
      d = path_->at(in.t_s + s);
    } else {
      d.pose = in.desired.pose + s * in.desired.velocity + 0.5 * s * s * in.desired.acceleration;
      d.velocity = in.desired.velocity + s * in.desired.acceleration;
      d.acceleration = in.desired.acceleration;
    }
    const Vec3 decay = (-params_.kp * s).array().exp();
    Vec3 predicted = d.pose - e0.cwiseProduct(decay);
    if (i == 0) predicted = in.pose;
    ref_[i] = trackingVelocityReference(d, predicted, params_.kp);
    if (!ref_[i].allFinite()) return false;
  }
  return true;
}

void MpcController::buildQp(const ControllerInput& in) noexcept {
  const double T = in.dt_s;
  const double theta = in.pose.z();
  const model::DiscreteErrorModel dm = model_.discretise(ref_[0], theta, T);  // eq. 25–26

  // u_r(k+i) = B⁺M₀K(ξ̇_r − c(ξ_r)) with ξ̇_r the reference's forward difference, so that
  // ξ_r(k+i+1) = ξ_r(k+i) + T·f(ξ_r, u_r) holds exactly on the model (B B⁺ = I).
  const Mat43 ff = model_.Bpinv(theta) * model_.massMatrix() * model_.K(theta);
  const double p = model_.p(theta);
  const double q = model_.q(theta);
  for (int i = 0; i < np_; ++i) {
    const Vec3& xr = ref_[i];
    const Vec3 c(q * xr.z() * xr.z(), -p * xr.z() * xr.z(), 0.0);
    ur_[i].noalias() = ff * ((ref_[i + 1] - xr) / T - c);
  }

  // Θ's blocks (eq. 29): CP^sQ = Σ_{l≤s} Ã^l B̃ (the lower block of P^sQ is always I₄).
  const Vec3 dw = params_.velocity_weight;
  g_[0] = dm.B;
  for (int s = 1; s < np_; ++s)
    g_[s].noalias() = dm.A * g_[s - 1] + dm.B;
  for (int s = 0; s < np_; ++s)
    dg_[s] = dw.asDiagonal() * g_[s];

  // Free response Φ₀ (ΔU = 0), with the drift of u_r (Γ).
  Vec3 e = in.velocity - ref_[0];
  Vec4 w = last_ - ur_[0];
  for (int i = 0; i < np_; ++i) {
    e = dm.A * e + dm.B * w;  // ũ(k+i) = w with ΔU = 0
    if (i + 1 < np_) w -= ur_[i + 1] - ur_[i];
    free_[i + 1] = e;
  }

  // H = 2(ΘᵀD̄Θ + R̄), block (j, j+δ) = Σ_{s=δ}^{N_p−1−j} G_sᵀ D G_{s−δ}: one running sum per
  // block diagonal δ, read off at the N_c tops it needs (no cancellation, ~N_p·N_c products).
  qp::MatrixMap H = problem_->H();
  for (int delta = 0; delta < nc_; ++delta) {
    Eigen::Matrix4d acc = Eigen::Matrix4d::Zero();
    for (int s = delta; s < np_; ++s) {
      acc.noalias() += g_[s].transpose() * dg_[s - delta];
      const int j = np_ - 1 - s;
      if (j <= nc_ - 1 - delta) {
        const Eigen::Matrix4d b = 2.0 * acc;
        const Eigen::Index row = Eigen::Index{4} * j;
        const Eigen::Index col = Eigen::Index{4} * (j + delta);
        H.block<4, 4>(row, col) = b;
        if (delta > 0) H.block<4, 4>(col, row) = b.transpose();
      }
    }
  }
  for (int k = 0; k < 4 * nc_; ++k)
    H(k, k) += 2.0 * params_.force_rate_weight;
  H(nv_ - 1, nv_ - 1) = 2.0 * params_.slack_weight;

  // g = [2ΘᵀD̄Φ₀; 0] (eq. 30).
  qp::VectorMap g = problem_->g();
  for (int j = 0; j < nc_; ++j) {
    Vec4 gj = Vec4::Zero();
    for (int s = 0; s + j + 1 <= np_; ++s)
      gj.noalias() += dg_[s].transpose() * free_[s + j + 1];
    g.segment<4>(Eigen::Index{4} * j) = 2.0 * gj;
  }
  g[nv_ - 1] = 0.0;

  // Bounds: |Δu| ≤ Δf_max·T (rate), 0 ≤ ε ≤ ε_max.
  const double du = limits_.max_rate_nps * T;
  problem_->lb().head(4 * nc_).setConstant(-du);
  problem_->ub().head(4 * nc_).setConstant(du);
  problem_->lb()[nv_ - 1] = 0.0;
  problem_->ub()[nv_ - 1] = params_.max_slack;

  // Rows: force limits on the accumulated input, then the slack-softened speed limits.
  qp::MatrixMap a = problem_->A();
  qp::VectorMap lba = problem_->lbA();
  qp::VectorMap uba = problem_->ubA();
  for (int j = 0; j < nc_; ++j)
    for (int wh = 0; wh < 4; ++wh) {
      lba[4 * j + wh] = -limits_.max_force_n - last_[wh];
      uba[4 * j + wh] = limits_.max_force_n - last_[wh];
    }
  for (int i = 1; i <= np_; ++i) {
    const int row0 = 4 * nc_ + kSpeedRowsPerStep * (i - 1);
    for (int c = 0; c < 3; ++c) {
      const int up = row0 + 2 * c;
      for (int j = 0; j < std::min(i, nc_); ++j)
        for (int wh = 0; wh < 4; ++wh) {
          const double v = g_[i - 1 - j](c, wh);
          a(up, 4 * j + wh) = v;
          a(up + 1, 4 * j + wh) = v;
        }
      const double offset = ref_[i][c] + free_[i][c];
      lba[up] = -qp::kInf;
      uba[up] = params_.max_velocity[c] - offset;
      lba[up + 1] = -params_.max_velocity[c] - offset;
      uba[up + 1] = qp::kInf;
    }
  }
}

void MpcController::shiftWarmStart() noexcept {
  // Stage j of the last solution is stage j − 1 now; stage 0 (applied) and step 1 leave.
  shifted_count_ = 0;
  const int speed0 = nv_ + 4 * nc_;
  for (const qp::ActiveConstraint& e : solver_->warmStart()) {
    int idx = e.index;
    if (idx < 4 * nc_ || (idx >= nv_ && idx < speed0)) {
      const int local = idx < nv_ ? idx : idx - nv_;
      if (local < 4) continue;
      idx -= 4;
    } else if (idx >= speed0) {
      if (idx - speed0 < kSpeedRowsPerStep) continue;
      idx -= kSpeedRowsPerStep;
    }
    shifted_[shifted_count_++] = {idx, e.side, e.multiplier};
  }
  solver_->setWarmStart({shifted_.data(), static_cast<std::size_t>(shifted_count_)});
}

ControllerOutput MpcController::update(const ControllerInput& in) noexcept {
  const bool finite = in.pose.allFinite() && in.velocity.allFinite() && std::isfinite(in.t_s) &&
                      std::isfinite(in.dt_s) && in.dt_s > 0.0 &&
                      (!in.velocity_horizon.empty() ||
                       (in.desired.pose.allFinite() && in.desired.velocity.allFinite() &&
                        in.desired.acceleration.allFinite()));
  if (!finite || !buildReference(in)) return invalid(in.dt_s);
  buildQp(in);

  qp::QpOptions options;
  options.max_iterations = params_.max_iterations;
  options.warm_start = params_.warm_start;
  shifted_count_ = 0;
  if (params_.warm_start) shiftWarmStart();
  const qp::QpView view = problem_->view();
  diag_.qp = solver_->solve(view, options);
  diag_.solved = true;
  if (failures_pending_ > 0) {  // an injected failure: from here on, exactly a real one
    --failures_pending_;
    ++failures_injected_;
    diag_.qp.status = qp::QpStatus::kMaxIterations;
  }
  if (observer_ != nullptr) observer_->onQp(view, lastWarmStart(), diag_.qp, solver_->x());
  if (diag_.qp.status != qp::QpStatus::kOptimal) {
    diag_.slack = 0.0;
    return {last_, ControlStatus::kSolverFailed};  // hold u(k−1) (SPEC §6)
  }
  const qp::ConstVectorMap z = solver_->x();
  diag_.slack = z[nv_ - 1];
  Vec3 planned = free_[1];
  for (int wh = 0; wh < 4; ++wh)
    planned += g_[0].col(wh) * z[wh];
  diag_.predicted_velocity = ref_[1] + planned;
  // eq. 33; the clamp only removes the solver's tolerance-sized excursions.
  last_ = limitForce(last_ + z.head<4>(), last_, limits_, in.dt_s);
  return {last_, ControlStatus::kOk};
}

}  // namespace walker::control
