#include "walker/control/ilc_controller.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "walker/util/angle.hpp"

namespace walker::control {

double smoothSig(double e, double varpi, double delta) noexcept {
  // e (e² + δ²)^{(ϖ−1)/2}: sign(e)|e|^ϖ for |e| ≫ δ, linear with slope δ^{ϖ−1} near 0.
  return e * std::pow(e * e + delta * delta, 0.5 * (varpi - 1.0));
}

double smoothSigSlope(double e, double varpi, double delta) noexcept {
  const double s = e * e + delta * delta;
  return std::pow(s, 0.5 * (varpi - 3.0)) * (delta * delta + varpi * e * e);
}

double smoothSigInverse(double y, double varpi, double delta) noexcept {
  if (!std::isfinite(y)) return y;
  if (y == 0.0) return 0.0;
  // On e > 0 smoothSig is increasing and concave, and lies below both e δ^{ϖ−1} and e^ϖ: the
  // larger of their inverses is below the root, and Newton from below climbs to it monotonically.
  const double a = std::abs(y);
  double e = std::max(a * std::pow(delta, 1.0 - varpi), std::pow(a, 1.0 / varpi));
  for (int i = 0; i < 60; ++i) {
    const double step = (smoothSig(e, varpi, delta) - a) / smoothSigSlope(e, varpi, delta);
    e -= step;
    if (std::abs(step) <= 1e-15 * std::max(e, 1e-300)) break;
  }
  return std::copysign(e, y);
}

Vec3 heldPositionError(const Vec3& departure, const IlcParams& p) noexcept {
  Vec3 e;
  for (int i = 0; i < kDof; ++i)
    e[i] = smoothSigInverse(departure[i] / p.r1[i], p.varpi, p.delta_e);
  return e;
}

std::string IlcParams::validate() const {
  std::ostringstream s;
  auto positive = [&](const char* name, double v) {
    if (s.str().empty() && !(std::isfinite(v) && v > 0.0))
      s << name << " must be a finite number > 0, got " << v;
  };
  auto positive3 = [&](const char* name, const Vec3& v) {
    if (s.str().empty() && !(v.allFinite() && (v.array() > 0.0).all()))
      s << name << " must be finite and > 0 on every axis";
  };
  if (!(std::isfinite(omega) && omega >= 0.0)) s << "omega must be a finite number >= 0";
  positive3("r1", r1);
  positive3("r2", r2);
  if (s.str().empty() && !(varpi > 0.0 && varpi < 1.0))
    s << "varpi must be in (0, 1), got " << varpi;
  if (s.str().empty() && !(std::isfinite(learning_gain) && learning_gain >= 0.0))
    s << "learning_gain must be a finite number >= 0, got " << learning_gain;
  positive("delta_e", delta_e);
  positive("delta_z", delta_z);
  if (s.str().empty() && !(std::isfinite(sigma_max) && sigma_max >= 0.0))
    s << "sigma_max must be a finite number >= 0, got " << sigma_max;
  positive3("eta_max", eta_max);
  if (s.str().empty() && !(std::isfinite(learning_smoothing_s) && learning_smoothing_s >= 0.0))
    s << "learning_smoothing_s must be a finite number >= 0, got " << learning_smoothing_s;
  return s.str();
}

std::string ActiveTrainingParams::validate() const {
  if (auto e = ilc.validate(); !e.empty()) return "ilc." + e;
  if (auto e = decision.validate(); !e.empty()) return "decision." + e;
  std::ostringstream s;
  if (!(std::isfinite(period_s) && period_s > 0.0))
    s << "period_s must be a finite number > 0";
  else if (samples == 0 || samples > kIlcMaxSamples)
    s << "repetition_s: a repetition of " << samples << " loop periods does not fit the learning "
      << "memory of " << kIlcMaxSamples << " samples (shorten it or lower loop.rate_hz)";
  else if (patient_velocity_window > WalkingVelocityFilter::kMaxWindow)
    s << "decision.patient_velocity_window_s: " << patient_velocity_window
      << " loop periods exceed the filter's " << WalkingVelocityFilter::kMaxWindow;
  return s.str();
}

IlcController::IlcController(const model::RobotModel& model, const ActiveTrainingParams& params,
                             const ForceLimits& limits)
    : model_(model),
      params_(params),
      limits_(limits),
      decision_(params.decision, params.seed),
      filter_(params.patient_velocity_window) {
  if (auto e = params.validate(); !e.empty()) throw std::invalid_argument("active." + e);
  if (auto e = limits.validate(); !e.empty()) throw std::invalid_argument("limits." + e);
  learned_.samples = params.samples;
  current_.fill(Vec3::Zero());
}

void IlcController::reset(const Vec4& applied_force) noexcept {
  last_ = applied_force.allFinite() ? applied_force : Vec4(Vec4::Zero());
  started_ = false;
  faulted_ = false;
  filter_.reset();
  q_at_start_ = decision_.q();
  // The exploration of repetition k draws from stream k of the seed: a run resumed from a
  // learning file repeats exactly what an uninterrupted run would have done.
  decision_.reseed(util::Rng(params_.seed).fork(learned_.repetitions + 1ULL));
  std::copy_n(learned_.eta.begin(), params_.samples, current_.begin());
  cycle_ = Cycle{};
}

ControllerOutput IlcController::fault(double dt) noexcept {
  faulted_ = true;
  cycle_.learned = false;
  last_ = limitForce(Vec4::Zero(), last_, limits_, std::isfinite(dt) && dt > 0.0 ? dt : 0.0);
  return {last_, ControlStatus::kInvalidInput};
}

ControllerOutput IlcController::update(const ControllerInput& in) noexcept {
  const bool finite = std::isfinite(in.t_s) && std::isfinite(in.dt_s) && in.dt_s > 0.0 &&
                      in.pose.allFinite() && in.velocity.allFinite() &&
                      in.patient_velocity.allFinite() && in.desired.pose.allFinite() &&
                      in.desired.velocity.allFinite() && in.desired.acceleration.allFinite();
  if (!finite || faulted_) return fault(in.dt_s);

  const IlcParams& p = params_.ilc;
  const double t = std::max(in.t_s, 0.0);
  const auto sample = static_cast<std::size_t>(std::llround(t / params_.period_s));
  const bool in_memory = sample < params_.samples;

  // eq. 8: errors against the path and against the decided velocity.
  Vec3 e1 = in.pose - in.desired.pose;
  e1.z() = util::wrapAngle(e1.z());
  const Vec3 e1_dot = in.velocity - in.desired.velocity;
  if (!started_) {
    started_ = true;
    e1_start_ = e1;                  // e₁(0): the σ term's weight for this repetition
    decision_.restart(in.velocity);  // V(0): the robot's velocity (0 in the paper's case)
    prescribed_last_ = in.desired.velocity;
  }
  const Vec3 patient = filter_.update(in.patient_velocity, in.desired.velocity);
  const Vec3 v_decided =
      decision_.decide(patient, in.desired.velocity - prescribed_last_);  // §2, eq. 3–6
  prescribed_last_ = in.desired.velocity;
  // eq. 8's e₂ against V; or, with track_decided_velocity off, against ẋ_d (eq. 9 exact).
  const Vec3 v_reference = p.track_decided_velocity ? v_decided : in.desired.velocity;
  const Vec3 e2 = in.velocity - v_reference;

  // φ(e₁) = −R₁ sig(e₁)^ϖ and φ̇ = −R₁ ∂sig/∂e ė₁, both with the smooth sig so that e₁ = 0
  // (and e₁(0) = 0) leaves them finite.
  Vec3 phi;
  Vec3 phi_dot;
  for (int i = 0; i < kDof; ++i) {
    phi[i] = -p.r1[i] * smoothSig(e1[i], p.varpi, p.delta_e);
    phi_dot[i] = -p.r1[i] * smoothSigSlope(e1[i], p.varpi, p.delta_e) * e1_dot[i];
  }
  const Vec3 z = e2 - phi;  // eq. 8's auxiliary variable
  const double nz = z.norm();

  // η̂_k(t) = η̂_{k−1}(t) + ϑ z_k(t) (eq. 10 with the sign that makes eq. 17 hold), projected
  // onto the physical bound; beyond the repetition's memory there is nothing to learn from.
  const Vec3 eta_prev = in_memory ? learned_.eta[sample] : Vec3(Vec3::Zero());
  const Vec3 eta = (eta_prev + p.learning_gain * z).cwiseMax(-p.eta_max).cwiseMin(p.eta_max);

  // σ = min(eᵗ, σ_max): the paper's eᵗ grows without bound over a repetition.
  const double sigma = std::min(std::exp(std::min(t, 700.0)), p.sigma_max);
  Vec3 sig_z;
  for (int i = 0; i < kDof; ++i)
    sig_z[i] = smoothSig(z[i], p.varpi, p.delta_z);
  // eq. 10. z/‖z‖² (the generalised inverse of zᵀ) and z/‖z‖ are regularised with δ_z: finite
  // at z = 0, and no sample-rate chattering of the ω switching term.
  const Vec3 accel = in.desired.acceleration + phi_dot - e1 - eta -
                     sigma * e1_start_.squaredNorm() * z / (nz * nz + p.delta_z * p.delta_z) -
                     p.r2.cwiseProduct(sig_z) - p.omega * z / (nz + p.delta_z);
  const Vec4 desired = model_.Bpinv(in.pose.z()) * (model_.massMatrix() * accel);

  // Saturation by one common factor per limit, so that the direction of B u survives: first
  // the rate limit around the last command, then the magnitude limit.
  const double step = limits_.max_rate_nps * in.dt_s;
  const Vec4 change = desired - last_;
  const double largest_change = change.cwiseAbs().maxCoeff();
  const double rate_scale = largest_change > step ? step / largest_change : 1.0;
  Vec4 command = last_ + rate_scale * change;
  const double largest = command.cwiseAbs().maxCoeff();
  const double force_scale = largest > limits_.max_force_n ? limits_.max_force_n / largest : 1.0;
  command *= force_scale;
  const bool saturated = force_scale < 1.0;
  last_ = limitForce(command, last_, limits_, in.dt_s);

  // Anti-windup: where the wheels could not push as hard as asked, the error is the limits',
  // not the model's, and is not learned. (A rate-limited cycle is not counted: sensor noise
  // trips the rate limit for a cycle or two, and the command catches up right after.)
  const bool learn = in_memory && !(saturated && p.freeze_when_saturated);
  if (learn) current_[sample] = eta;

  cycle_.sample = sample;
  cycle_.patient_velocity = patient;
  cycle_.decided_velocity = v_decided;
  cycle_.velocity_reference = v_reference;
  cycle_.path_velocity = in.desired.velocity;
  cycle_.e1 = e1;
  cycle_.z = z;
  cycle_.eta = eta;
  cycle_.saturated = saturated;
  cycle_.rate_limited = rate_scale < 1.0;
  cycle_.learned = learn;
  return {last_, ControlStatus::kOk};
}

bool IlcController::finishRepetition() noexcept {
  if (faulted_ || !started_) {
    // Never trust a faulted repetition: the Q-tables go back to where they were.
    decision_.setQ(q_at_start_);
    return false;
  }
  // The Q-filter of robust ILC: a centred (zero-phase) mean over learning_smoothing_s of η̂_k
  // before it becomes the next repetition's memory, so that the ϑ z_k(t) of sensor noise —
  // white, different in every repetition — averages out instead of adding up, repetition after
  // repetition, as a random walk in η̂.
  const auto n = static_cast<std::ptrdiff_t>(params_.samples);
  const auto half = static_cast<std::ptrdiff_t>(
      std::llround(0.5 * params_.ilc.learning_smoothing_s / params_.period_s));
  Vec3 sum = Vec3::Zero();
  std::ptrdiff_t lo = 0;
  std::ptrdiff_t hi = 0;  // the window is [lo, hi)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const std::ptrdiff_t want_lo = std::max<std::ptrdiff_t>(0, i - half);
    const std::ptrdiff_t want_hi = std::min(n, i + half + 1);
    for (; hi < want_hi; ++hi)
      sum += current_[static_cast<std::size_t>(hi)];
    for (; lo < want_lo; ++lo)
      sum -= current_[static_cast<std::size_t>(lo)];
    learned_.eta[static_cast<std::size_t>(i)] = sum / static_cast<double>(hi - lo);
  }
  learned_.q = decision_.q();
  ++learned_.repetitions;
  return true;
}

void IlcController::abandonRepetition() noexcept {
  decision_.setQ(q_at_start_);
  started_ = false;
}

std::string IlcController::restore(const ActiveLearning& learned) {
  if (learned.samples != params_.samples) {
    std::ostringstream s;
    s << "it was learned on a repetition of " << learned.samples << " samples, this one has "
      << params_.samples;
    return s.str();
  }
  for (std::size_t i = 0; i < learned.samples; ++i) {
    const Vec3& e = learned.eta[i];
    if (!e.allFinite() || (e.cwiseAbs().array() > params_.ilc.eta_max.array()).any())
      return "eta at sample " + std::to_string(i) + " is not finite or exceeds ilc.eta_max";
  }
  AxisQTables q = learned.q;
  if (!decision_.setQ(q)) return "a Q-table entry is not finite";
  learned_ = learned;
  return {};
}

void IlcController::forget() noexcept {
  learned_.eta.fill(Vec3::Zero());
  learned_.q = AxisQTables{};
  learned_.repetitions = 0;
  decision_.setQ(AxisQTables{});
}

}  // namespace walker::control
