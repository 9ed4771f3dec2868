#include "walker/cycle/control_cycle.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace walker::cycle {

namespace {

using control::Mode;
using control::StopPhase;

double ageS(std::int64_t now_ns, std::int64_t t_ns) noexcept {
  if (t_ns == kNeverNs) return std::numeric_limits<double>::infinity();
  return static_cast<double>(now_ns - t_ns) * 1e-9;
}

bool atRest(const Vec3& v, const StopLimits& s) noexcept {
  return v.head<2>().norm() < s.at_rest_speed_mps && std::abs(v.z()) < s.at_rest_rate_rps;
}

/// Errors counted since the last cycle; a counter that went back (a device reopened) counts 0.
std::uint64_t since(std::uint64_t now, std::uint64_t before) noexcept {
  return now >= before ? now - before : 0;
}

bool finite(const msg::ImuSample& s) noexcept {
  return s.accel_mps2.allFinite() && s.gyro_rps.allFinite() && s.angle_rad.allFinite();
}

CycleSetup checked(CycleSetup s) {
  if (!(std::isfinite(s.rate_hz) && s.rate_hz > 0.0))
    throw std::invalid_argument("loop.rate_hz must be > 0");
  if (!(std::isfinite(s.imu_rate_hz) && s.imu_rate_hz > 0.0))
    throw std::invalid_argument("hal.imu.rate_hz must be > 0");
  if (!s.path) throw std::invalid_argument("the control cycle needs a prescribed path");
  const StopLimits& st = s.stop;
  for (const double v : {st.decel_mps2, st.angular_decel_rps2, st.at_rest_speed_mps,
                         st.at_rest_rate_rps, st.at_rest_filter_s})
    if (!(std::isfinite(v) && v > 0.0))
      throw std::invalid_argument("stop: decelerations and at-rest thresholds must be > 0");
  if (s.psr.history_samples > static_cast<int>(kPsrCapacity))
    throw std::invalid_argument("psr.history_s: " + std::to_string(s.psr.history_samples) +
                                " samples at the loop rate exceed the history capacity of " +
                                std::to_string(kPsrCapacity));
  if (!(std::isfinite(s.guard_decel_mps2) && s.guard_decel_mps2 > 0.0))
    throw std::invalid_argument("supervisor.fall_guard_decel_mps2 must be > 0");
  if (std::abs(s.active.period_s * s.rate_hz - 1.0) > 1e-9)
    throw std::invalid_argument("active: the learning memory's period must be the loop period");
  return s;
}

}  // namespace

bool parseGuardReference(const std::string& name, GuardReference& out) noexcept {
  static constexpr std::pair<const char*, GuardReference> kNames[] = {
      {"psr", GuardReference::kPsr},
      {"persistence", GuardReference::kPersistence},
      {"blend", GuardReference::kBlend},
      {"decel", GuardReference::kDecel}};
  for (const auto& [n, g] : kNames)
    if (name == n) {
      out = g;
      return true;
    }
  return false;
}

ControlCycle::ControlCycle(CycleSetup setup) : ControlCycle(checked(std::move(setup)), 0) {}

ControlCycle::ControlCycle(CycleSetup s, int)
    : dt_(1.0 / s.rate_hz),
      imu_period_ns_(1e9 / s.imu_rate_hz),
      model_(s.robot),
      prescription_(std::move(s.path)),
      limits_(s.limits),
      stop_(s.stop),
      join_(s.join),
      paced_(s.pacing),
      trigger_(s.trigger),
      risk_(s.caution),
      guard_(s.guard),
      guard_decel_mps2_(s.guard_decel_mps2),
      mpc_owner_(std::make_unique<control::MpcController>(model_, s.mpc, s.limits)),
      mpc_(*mpc_owner_),
      tracking_(model_, s.tracking, s.limits),
      ilc_(model_, s.active, s.limits),
      track_(s.track == TrackControllerKind::kMpc ? static_cast<control::WheelController*>(&mpc_)
                                                  : &tracking_),
      supervisor_(s.supervisor),
      psr_(s.psr, s.psr_initial),
      pose_check_(s.plausibility),
      drive_check_(s.plausibility),
      np_(s.mpc.prediction_horizon) {
  if (s.fall_model) fall_.emplace(*s.fall_model, s.fall);
  paced_.start(join_);
  mpc_.setPath(&paced_);  // the MPC looks ahead along the joined, paced reference
}

const CycleOutput& ControlCycle::step(const CycleInput& received) noexcept {
  out_.fall_onset = false;
  out_.learning_updated = false;
  const CycleInput& in = screenPose(received);  // a camera pose the walker cannot reach: refused
  const ImuStage imu = takeImu(in);             // 1. IMU → fall predictor, decimation
  const Ages ages = agesOf(in);  // 2.–3. UDP and CAN: the newest samples and their ages
  if (in.pose.t_ns != kNeverNs && in.pose.pose.allFinite()) last_pose_ = in.pose.pose;
  predictPatient(in);  // 4. PSR
  const Motion motion = motionOf(in, ages);
  watchPatient(in, ages, motion);  // the fall trigger; how far the patient lags
  const control::SupervisorDecision& d =
      supervisor_.step(health(in, imu, ages, motion), in.command);  // 5. supervisor
  if (d.entered) begin(in, d, motion);
  // The supervisor was shown a stale pose: the next one has nothing to be judged by — unless
  // SAFE_STOP is latched, which brakes on the wheels rather than on a camera caught jumping.
  if (!(ages.pose_s <= supervisor_.params().pose_timeout_s) && d.mode != Mode::kSafeStop)
    pose_check_.forget();
  gradeRisk(imu, ages, d);  // the risk tier the mode's reference acts on
  const control::ControllerOutput u = drive(in, d, motion);  // 6. reference, controller, limits
  out_.force_n = u.force_n;                                  // 7. (the loop writes the bus)
  out_.enable = d.phase != StopPhase::kReleased;
  out_.decision = d;
  record(in, imu, ages, motion, u);  // 8. telemetry
  return out_;
}

const CycleInput& ControlCycle::screenPose(const CycleInput& received) noexcept {
  screened_ = received;
  const msg::RobotPoseSample& p = received.pose;
  if (p.t_ns != kNeverNs && p.t_ns != pose_seen_ns_) {  // a sample not judged yet
    pose_seen_ns_ = p.t_ns;
    // A non-finite pose is not judged: it is a non-finite input, SAFE_STOP at once.
    if (!p.pose.allFinite() ||
        pose_check_.accept(p.pose, p.t_ns, supervisor_.params().pose_timeout_s))
      pose_ = p;
  }
  screened_.pose = pose_;  // refused: the last plausible one, ageing towards its timeout
  return screened_;
}

ControlCycle::ImuStage ControlCycle::takeImu(const CycleInput& in) noexcept {
  ImuStage st;
  const std::size_t n = std::min(in.imu.size(), kMaxImuPerCycle);
  // Samples read together carry one receipt time, but left the sensor one period apart: space
  // them back from their receipt so that the fall predictor sees the sensor's own rhythm.
  std::array<std::int64_t, kMaxImuPerCycle> t{};
  int run = 0;
  for (std::size_t j = n; j-- > 0;) {
    run = (j + 1 < n && in.imu[j].t_ns == in.imu[j + 1].t_ns) ? run + 1 : 0;
    t[j] = in.imu[j].t_ns - std::llround(run * imu_period_ns_);
  }
  Vec3 accel = Vec3::Zero(), gyro = Vec3::Zero(), world = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    msg::ImuSample s = in.imu[i];
    s.t_ns = imu_last_ns_ == kNeverNs ? t[i] : std::max(t[i], imu_last_ns_ + 1);
    imu_last_ns_ = s.t_ns;
    imu_received_ns_ = in.imu[i].t_ns;
    if (!finite(s)) {
      st.non_finite = true;
      continue;
    }
    if (fall_) out_.fall_onset = fall_->push(s).onset || out_.fall_onset;
    accel += s.accel_mps2;
    gyro += s.gyro_rps;
    world += predict::worldAngularRate(s.gyro_rps, s.angle_rad);
    imu_angle_ = s.angle_rad;
    ++st.count;
  }
  if (st.count > 0) {  // else the previous cycle's values are held
    const double k = 1.0 / st.count;
    imu_accel_ = k * accel;
    imu_gyro_ = k * gyro;
    imu_gyro_world_ = k * world;
  }
  return st;
}

ControlCycle::Ages ControlCycle::agesOf(const CycleInput& in) const noexcept {
  return {ageS(in.now_ns, imu_received_ns_), ageS(in.now_ns, in.speed.t_ns),
          ageS(in.now_ns, in.pose.t_ns), ageS(in.now_ns, in.drives.feedback_ns)};
}

void ControlCycle::predictPatient(const CycleInput& in) noexcept {
  if (in.psr != nullptr) psr_.apply(*in.psr);
  // One sample per cycle (the held values when a datagram was lost): the history is uniform.
  if (in.speed.t_ns != kNeverNs) psr_.push(imu_gyro_world_, in.speed.velocity);
  const auto n = static_cast<std::size_t>(np_);
  psr_.predict(std::span<Vec3>(psr_out_.data(), n));
  // ξ_r(k): the patient now; then k+1 … k+N_p as the guard's reference says.
  const Vec3 now = in.speed.velocity;
  horizon_[0] = now;
  const double speed0 = now.head<2>().norm();
  for (std::size_t i = 1; i <= n; ++i) {
    Vec3& v = horizon_[i];
    switch (guard_) {
      case GuardReference::kPsr:
        v = psr_out_[i - 1];
        break;
      case GuardReference::kPersistence:
        v = now;
        break;
      case GuardReference::kBlend:
        v = 0.5 * (now + psr_out_[i - 1]);
        break;
      case GuardReference::kDecel: {
        const double speed =
            std::max(0.0, speed0 - guard_decel_mps2_ * static_cast<double>(i) * dt_);
        v = speed0 > 0.0 ? Vec3(now * (speed / speed0)) : Vec3(Vec3::Zero());
        break;
      }
    }
  }
}

void ControlCycle::watchPatient(const CycleInput& in, const Ages& ages,
                                const Motion& motion) noexcept {
  const control::SupervisorParams& p = supervisor_.params();
  control::FallTriggerInput t;
  t.dt_s = dt_;
  t.lstm_alarm = fall_ && fall_->alarmActive();
  t.patient_fresh = ages.speed_s <= p.speed_timeout_s && in.speed.velocity.allFinite();
  t.patient_velocity = in.speed.velocity;
  t.walker_fresh = motion.fresh;
  t.walker_pose = motion.pose;
  t.walker_velocity = motion.velocity;
  t.lean_fresh = fall_ && ages.imu_s <= p.imu_timeout_s;
  t.lean_rad = fall_ ? fall_->tilt() : 0.0;
  trigger_.update(t);
}

void ControlCycle::gradeRisk(const ImuStage& imu, const Ages& ages,
                             const control::SupervisorDecision& d) noexcept {
  control::RiskInput r;
  r.dt_s = dt_;
  r.acting = d.phase == StopPhase::kNone && (d.mode == Mode::kTrack || d.mode == Mode::kActive);
  r.leading = d.mode == Mode::kActive;
  r.guard_mode = d.mode == Mode::kFallGuard;
  r.guard_sources = trigger_.sources();
  r.caution_alarm = fall_ && fall_->cautionActive();
  r.imu_fresh = fall_ && !imu.non_finite && ages.imu_s <= supervisor_.params().imu_timeout_s;
  r.lag_m = trigger_.lag();
  r.speed_gap_mps = trigger_.speedGap();
  r.lean_rad = trigger_.lean();
  r.lean_valid = std::isfinite(r.lean_rad) && fall_ && std::isfinite(fall_->tilt());
  risk_.update(r);
}

ControlCycle::Motion ControlCycle::motionOf(const CycleInput& in, const Ages& ages) const noexcept {
  const control::SupervisorParams& p = supervisor_.params();
  Motion m;
  if (ages.pose_s <= p.pose_timeout_s && in.pose.pose.allFinite() && in.pose.velocity.allFinite()) {
    m.pose = in.pose.pose;
    m.velocity = in.pose.velocity;
    m.fresh = true;
    return m;
  }
  // No camera: the last pose it gave, and the velocity from the wheels (a controlled stop).
  m.pose = last_pose_;
  if (ages.drive_s <= p.drive_timeout_s && in.drives.wheel_speed_mps.allFinite()) {
    m.velocity = model_.velocityFromRimSpeeds(in.drives.wheel_speed_mps, m.pose.z());
    m.fresh = m.velocity.allFinite();
  }
  return m;
}

control::SupervisorInput ControlCycle::health(const CycleInput& in, const ImuStage& imu,
                                              const Ages& ages, const Motion& motion) noexcept {
  control::SupervisorInput h;
  h.dt_s = dt_;
  h.imu_age_s = ages.imu_s;
  h.speed_age_s = ages.speed_s;
  h.pose_age_s = ages.pose_s;
  h.drive_age_s = ages.drive_s;
  const bool inputs_finite = in.speed.velocity.allFinite() && in.pose.pose.allFinite() &&
                             in.pose.velocity.allFinite() && in.drives.wheel_speed_mps.allFinite();
  h.non_finite = imu.non_finite || !inputs_finite ||
                 last_status_ == control::ControlStatus::kInvalidInput || !force_.allFinite();
  h.solver_failed = last_status_ == control::ControlStatus::kSolverFailed;
  h.overrun = in.overrun;
  const DriveInput& dr = in.drives;
  // The drives' rim speeds against those the camera's velocity implies (inverse kinematics):
  // judged while both are fresh, finite and the camera's own.
  const control::SupervisorParams& p = supervisor_.params();
  const bool camera =
      ages.pose_s <= p.pose_timeout_s && in.pose.pose.allFinite() && in.pose.velocity.allFinite();
  const bool feedback = ages.drive_s <= p.drive_timeout_s && dr.wheel_speed_mps.allFinite();
  const Vec4 implied = camera ? model_.rimSpeeds(in.pose.velocity, in.pose.pose.z()) : Vec4::Zero();
  h.drive_disagreement = drive_check_.update(dr.wheel_speed_mps, implied, camera && feedback, dt_);
  h.drive_fault = !dr.bus_ok || dr.state == 2 /* protocol::DriveState::kFault */ ||
                  dr.faults != 0 || dr.fault_frames > last_fault_frames_;
  last_fault_frames_ = dr.fault_frames;
  const LinkErrorCounts& e = in.link_errors;
  h.link_errors = static_cast<std::uint32_t>(
      std::min<std::uint64_t>(since(e.imu_checksum, last_errors_.imu_checksum) +
                                  since(e.udp_corrupt, last_errors_.udp_corrupt) +
                                  since(e.can_error_frames, last_errors_.can_error_frames),
                              0xFFFFFFFFU));
  last_errors_ = e;
  // In ACTIVE the patient leads (paper 001): his distance from the frame is the training's own
  // variable, paced but no sign of a fall; the predictor and the lean still are.
  constexpr std::uint8_t kLagSources = control::kSourceDisplacement | control::kSourceSpeedGap;
  const bool leading = supervisor_.decision().mode == Mode::kActive;
  h.fall_alarm = (trigger_.sources() & (leading ? ~kLagSources : 0xFF)) != 0;
  h.fall_model_loaded = fall_.has_value();
  const double a = std::min(1.0, dt_ / stop_.at_rest_filter_s);
  if (motion.fresh) walker_lp_ += a * (motion.velocity - walker_lp_);
  if (in.speed.velocity.allFinite()) patient_lp_ += a * (in.speed.velocity - patient_lp_);
  h.walker_at_rest = motion.fresh && atRest(walker_lp_, stop_);
  h.patient_at_rest =
      ages.speed_s <= supervisor_.params().speed_timeout_s && atRest(patient_lp_, stop_);
  h.forces_released = (force_.array() == 0.0).all();
  h.can_brake = motion.fresh;
  h.repetition_done = repetition_done_;
  return h;
}

control::WheelController& ControlCycle::controllerFor(Mode m) noexcept {
  return m == Mode::kActive ? static_cast<control::WheelController&>(ilc_) : *track_;
}

void ControlCycle::begin(const CycleInput& in, const control::SupervisorDecision& d,
                         const Motion& motion) noexcept {
  mode_start_ns_ = in.deadline_ns;
  if (d.transitioned && d.transition.from == Mode::kActive && d.transition.to != Mode::kActive) {
    // A repetition that ran to its end is learned; one cut short is never trusted.
    if (d.transition.cause == control::Cause::kRepetitionDone)
      out_.learning_updated = ilc_.finishRepetition();
    else
      ilc_.abandonRepetition();
  }
  switch (d.mode) {
    case Mode::kTrack:
    case Mode::kActive: {
      join_.start(*prescription_, motion.pose, motion.velocity);
      paced_.start(join_);
      trigger_.reset();  // the session starts with the patient at the support point
      risk_.reset();
      repetition_done_ = false;
      control::WheelController& c = controllerFor(d.mode);
      c.reset(force_);
      last_controller_ = &c;
      break;
    }
    case Mode::kFallGuard:
      // The TRACK controller goes on, on the patient's velocity, under an envelope that falls
      // from the patient's speed at entry (the walker, faster, comes down to him first).
      guard_speed0_ = in.speed.velocity.head<2>().norm();
      guard_rate0_ = std::max(std::abs(motion.velocity.z()), std::abs(in.speed.velocity.z()));
      if (!std::isfinite(guard_speed0_) || !std::isfinite(guard_rate0_))
        guard_speed0_ = guard_rate0_ = 0.0;
      break;
    default:
      // A stop: braking plans from the walker's velocity every cycle.
      break;
  }
}

void ControlCycle::guardHorizon(double since_entry_s) noexcept {
  // The gentle stop together with the patient (SPEC §8): the patient's velocity, never faster
  // than an envelope that falls at the guard's deceleration — a patient who slows is followed
  // down, one who keeps walking (a stumble he recovered from, following the frame) is brought
  // to a stop with it.
  for (int i = 0; i <= np_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double t = since_entry_s + i * dt_;
    const double speed_cap = std::max(0.0, guard_speed0_ - guard_decel_mps2_ * t);
    const double rate_cap = std::max(0.0, guard_rate0_ - stop_.angular_decel_rps2 * t);
    Vec3 v = horizon_[k];
    const double speed = v.head<2>().norm();
    if (speed > speed_cap) v.head<2>() *= speed_cap / speed;
    v.z() = std::clamp(v.z(), -rate_cap, rate_cap);
    guard_ref_[k] = v;
  }
}

void ControlCycle::brakingHorizon(const Vec3& from) noexcept {
  // The walker's velocity now, ramped to zero at the stop deceleration — translation along its
  // own direction, rotation on its own — and planned afresh every cycle from where the walker
  // is (a ramp fixed at the start of the stop would make the MPC catch up with it, harder than
  // the deceleration allows, whenever the walker lags behind the ramp).
  brake_from_ = from;
  const double speed0 = brake_from_.head<2>().norm();
  const double rate0 = std::abs(brake_from_.z());
  for (int i = 0; i <= np_; ++i) {
    const double t = i * dt_;
    const double speed = std::max(0.0, speed0 - stop_.decel_mps2 * t);
    const double rate = std::max(0.0, rate0 - stop_.angular_decel_rps2 * t);
    Vec3& v = brake_[static_cast<std::size_t>(i)];
    v.head<2>() = speed0 > 0.0 ? Vec2(brake_from_.head<2>() * (speed / speed0)) : Vec2::Zero();
    v.z() = std::copysign(rate, brake_from_.z());
  }
}

control::ControllerOutput ControlCycle::run(control::WheelController& c,
                                            const control::ControllerInput& in) noexcept {
  if (&c != last_controller_) {  // a hand-over continues from the force the wheels push now
    c.reset(force_);
    last_controller_ = &c;
  }
  control::ControllerOutput u = c.update(in);
  if (!u.force_n.allFinite()) {
    u.force_n = control::limitForce(Vec4::Zero(), force_, limits_, dt_);
    u.status = control::ControlStatus::kInvalidInput;
  }
  return u;
}

control::ControllerOutput ControlCycle::drive(const CycleInput& in,
                                              const control::SupervisorDecision& d,
                                              const Motion& motion) noexcept {
  control::ControllerInput& ci = ci_;
  ci = control::ControllerInput{};
  ci.t_s = static_cast<double>(in.deadline_ns - mode_start_ns_) * 1e-9;
  ci.dt_s = dt_;
  ci.pose = motion.pose;
  ci.velocity = motion.velocity;
  ci.patient_velocity = in.speed.velocity;
  const std::span<const Vec3> guarded(guard_ref_.data(), static_cast<std::size_t>(np_) + 1);
  const std::span<const Vec3> braking(brake_.data(), static_cast<std::size_t>(np_) + 1);
  control::ControllerOutput u{force_, control::ControlStatus::kOk};
  switch (d.mode) {
    case Mode::kTrack:
      paced_.advance(ci.t_s, trigger_.lag(), risk_.tier() == control::Tier::kCaution);
      ci.desired = paced_.at(ci.t_s);
      u = run(*track_, ci);
      break;
    case Mode::kActive: {
      paced_.advance(ci.t_s, trigger_.lag(), risk_.tier() == control::Tier::kCaution);
      ci.desired = paced_.at(ci.t_s);
      u = run(ilc_, ci);
      const auto samples = static_cast<double>(ilc_.params().samples);
      repetition_done_ = ci.t_s >= (samples - 1.5) * dt_;  // this was the memory's last sample
      break;
    }
    case Mode::kFallGuard:
      guardHorizon(ci.t_s);
      ci.desired.pose = motion.pose;
      ci.desired.velocity = guard_ref_[0];
      ci.velocity_horizon = guarded;
      u = run(*track_, ci);
      break;
    default:
      if (d.phase == StopPhase::kBraking && motion.fresh) {
        brakingHorizon(motion.velocity);
        ci.desired.pose = motion.pose;
        ci.desired.velocity = brake_[0];
        ci.velocity_horizon = braking;
        u = run(*track_, ci);
        if (u.status == control::ControlStatus::kSolverFailed) {
          // Holding u(k−1) (SPEC §6) would keep pushing a walker that must stop: a failed
          // solve while braking ramps the forces towards zero instead, and the controller
          // starts again from that force at its next solve.
          u.force_n = control::limitForce(Vec4::Zero(), force_, limits_, dt_);
          last_controller_ = nullptr;
        }
      } else {
        // Releasing (or braking blind): forces to zero at the rate limit; released: zero.
        const bool ramp = d.phase == StopPhase::kBraking || d.phase == StopPhase::kReleasing;
        u.force_n =
            ramp ? control::limitForce(Vec4::Zero(), force_, limits_, dt_) : Vec4(Vec4::Zero());
        ci.desired.pose = motion.pose;
        last_controller_ = nullptr;
      }
      break;
  }
  force_ = u.force_n;
  last_status_ = u.status;
  solver_failures_ += u.status == control::ControlStatus::kSolverFailed ? 1 : 0;
  return u;
}

void ControlCycle::record(const CycleInput& in, const ImuStage& imu, const Ages& ages,
                          const Motion& motion, const control::ControllerOutput& u) noexcept {
  const control::SupervisorDecision& d = out_.decision;
  if (d.transitioned) last_cause_ = d.transition.cause;
  telemetry::TelemetryRecord& r = out_.record;
  r.t_s = static_cast<double>(in.deadline_ns) * 1e-9;
  r.mode = static_cast<std::uint8_t>(d.mode);
  r.phase = static_cast<std::uint8_t>(d.phase);
  r.armed = d.armed ? 1 : 0;
  r.cause = static_cast<std::uint8_t>(last_cause_);
  r.control_status = static_cast<std::uint8_t>(u.status);
  r.ref_pose = ci_.desired.pose;
  r.ref_velocity = ci_.desired.velocity;
  r.measured_pose = motion.pose;
  r.measured_velocity = motion.velocity;
  r.force_command = u.force_n;
  r.enable = out_.enable ? 1 : 0;
  r.wheel_speed = in.drives.wheel_speed_mps;
  r.patient_velocity_measured = in.speed.velocity;
  r.imu_accel = imu_accel_;
  r.imu_gyro = imu_gyro_;
  r.imu_angle = imu_angle_;
  r.imu_gyro_world = imu_gyro_world_;
  r.imu_samples = static_cast<std::uint8_t>(std::min(imu.count, 255));
  r.fall_probability = fall_ ? static_cast<double>(fall_->probability()) : 0.0;
  r.fall_alarm = trigger_.sources();  // control::FallSource bits
  r.risk_tier = static_cast<std::uint8_t>(risk_.tier());
  r.risk_sources = risk_.sources();
  r.psr_velocity = psr_out_[static_cast<std::size_t>(np_ - 1)];
  r.imu_age_s = ages.imu_s;
  r.speed_age_s = ages.speed_s;
  r.pose_age_s = ages.pose_s;
  r.drive_age_s = ages.drive_s;
  const bool solved = last_controller_ == &mpc_ && mpc_.diagnostics().solved;
  r.solver_iterations =
      solved ? static_cast<std::uint16_t>(std::min(mpc_.diagnostics().qp.iterations, 65535)) : 0;
}

}  // namespace walker::cycle
