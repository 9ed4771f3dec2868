#include "walker/control/supervisor.hpp"

#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace walker::control {

namespace {
constexpr std::size_t kModes = kModeCount;

bool positiveFinite(double v) {
  return std::isfinite(v) && v > 0.0;
}
}  // namespace

const char* toString(StopPhase p) noexcept {
  switch (p) {
    case StopPhase::kNone:
      return "none";
    case StopPhase::kBraking:
      return "braking";
    case StopPhase::kReleasing:
      return "releasing";
    case StopPhase::kReleased:
      return "released";
  }
  return "unknown";
}

const char* toString(OperatorCommand c) noexcept {
  switch (c) {
    case OperatorCommand::kNone:
      return "none";
    case OperatorCommand::kArm:
      return "arm";
    case OperatorCommand::kDisarm:
      return "disarm";
    case OperatorCommand::kTrack:
      return "mode track";
    case OperatorCommand::kActive:
      return "mode active";
    case OperatorCommand::kStop:
      return "mode stop";
    case OperatorCommand::kResetFault:
      return "reset-fault";
    case OperatorCommand::kShutdown:
      return "shutdown";
  }
  return "unknown";
}

const char* toString(Cause c) noexcept {
  switch (c) {
    case Cause::kNone:
      return "none";
    case Cause::kOperatorTrack:
      return "operator: mode track";
    case Cause::kOperatorActive:
      return "operator: mode active";
    case Cause::kOperatorStop:
      return "operator: mode stop";
    case Cause::kOperatorDisarm:
      return "operator: disarm";
    case Cause::kOperatorReset:
      return "operator: reset-fault";
    case Cause::kShutdown:
      return "shutdown (SIGTERM/SIGINT)";
    case Cause::kFallAlarm:
      return "fall predicted";
    case Cause::kSessionEnded:
      return "walker and patient stood still: session ended";
    case Cause::kRepetitionDone:
      return "training repetition complete";
    case Cause::kImuTimeout:
      return "IMU timeout";
    case Cause::kSpeedTimeout:
      return "patient speed (IR) timeout";
    case Cause::kPoseTimeout:
      return "robot pose (camera) timeout";
    case Cause::kDriveTimeout:
      return "drive feedback timeout";
    case Cause::kNonFinite:
      return "non-finite value";
    case Cause::kSolverFailures:
      return "solver failure streak";
    case Cause::kOverruns:
      return "deadline overrun streak";
    case Cause::kDriveFault:
      return "drive fault";
    case Cause::kCrcStorm:
      return "checksum error storm";
    case Cause::kDriveDisagreement:
      return "drive feedback disagrees with the camera";
  }
  return "unknown";
}

bool isFault(Cause c) noexcept {
  return c >= Cause::kImuTimeout;
}

const char* toString(CommandResult r) noexcept {
  switch (r) {
    case CommandResult::kNone:
      return "none";
    case CommandResult::kAccepted:
      return "accepted";
    case CommandResult::kNotArmed:
      return "not armed (arm first)";
    case CommandResult::kNoFallModel:
      return "no fall model loaded: the walker never moves without its fall prediction";
    case CommandResult::kUnhealthy:
      return "an input is stale or faulty";
    case CommandResult::kLatched:
      return "SAFE_STOP is latched (reset-fault first)";
    case CommandResult::kFallGuard:
      return "a predicted fall ended this session (mode stop first)";
    case CommandResult::kStillStopping:
      return "still stopping (wait until the forces are released)";
    case CommandResult::kNoFault:
      return "no fault to reset";
    case CommandResult::kHeldIdle:
      return "held in IDLE";
    case CommandResult::kShuttingDown:
      return "shutting down";
  }
  return "unknown";
}

std::string SupervisorParams::validate() const {
  std::ostringstream s;
  const std::pair<const char*, double> times[] = {
      {"imu_timeout_s", imu_timeout_s},           {"speed_timeout_s", speed_timeout_s},
      {"pose_timeout_s", pose_timeout_s},         {"drive_timeout_s", drive_timeout_s},
      {"crc_storm_window_s", crc_storm_window_s}, {"stop_hold_s", stop_hold_s},
      {"stop_timeout_s", stop_timeout_s}};
  for (const auto& [name, v] : times)
    if (!positiveFinite(v)) {
      s << name << " must be a finite number > 0, got " << v;
      return s.str();
    }
  if (solver_failure_streak < 1)
    s << "solver_failure_streak must be >= 1, got " << solver_failure_streak;
  else if (overrun_streak < 1)
    s << "overrun_streak must be >= 1, got " << overrun_streak;
  else if (crc_storm_errors < 1)
    s << "crc_storm_errors must be >= 1, got " << crc_storm_errors;
  return s.str();
}

Supervisor::Supervisor(const SupervisorParams& params) : params_(params) {
  if (auto e = params.validate(); !e.empty()) throw std::invalid_argument("supervisor." + e);
}

void Supervisor::setParams(const SupervisorParams& params) noexcept {
  if (params.validate().empty()) params_ = params;
}

std::uint64_t Supervisor::transitions(Mode from, Mode to) const noexcept {
  return transitions_[static_cast<std::size_t>(from) * kModes + static_cast<std::size_t>(to)];
}

std::uint64_t Supervisor::transitionsBy(Cause c) const noexcept {
  return causes_[static_cast<std::size_t>(c)];
}

std::uint64_t Supervisor::commandResults(CommandResult r) const noexcept {
  return results_[static_cast<std::size_t>(r)];
}

bool Supervisor::moving() const noexcept {
  return d_.mode == Mode::kTrack || d_.mode == Mode::kFallGuard || d_.mode == Mode::kActive;
}

void Supervisor::go(Mode to, StopPhase phase, Cause cause) noexcept {
  d_.transition = {d_.mode, to, cause};
  d_.transitioned = true;
  d_.entered = true;
  ++transitions_[static_cast<std::size_t>(d_.mode) * kModes + static_cast<std::size_t>(to)];
  ++causes_[static_cast<std::size_t>(cause)];
  d_.mode = to;
  d_.phase = phase;
  phase_s_ = 0.0;
  still_s_ = 0.0;
}

Cause Supervisor::detectFault(const SupervisorInput& in) noexcept {
  solver_streak_ = in.solver_failed ? solver_streak_ + 1 : 0;
  overrun_streak_ = in.overrun ? overrun_streak_ + 1 : 0;
  // Link errors over a sliding window of kStormBuckets slices.
  storm_slice_s_ += in.dt_s;
  const double slice = params_.crc_storm_window_s / kStormBuckets;
  while (storm_slice_s_ >= slice) {
    storm_slice_s_ -= slice;
    storm_slice_ = (storm_slice_ + 1) % kStormBuckets;
    storm_[static_cast<std::size_t>(storm_slice_)] = 0;
  }
  storm_[static_cast<std::size_t>(storm_slice_)] += in.link_errors;
  const std::uint64_t storm = std::accumulate(storm_.begin(), storm_.end(), std::uint64_t{0});

  if (in.non_finite) return Cause::kNonFinite;
  if (in.drive_fault) return Cause::kDriveFault;
  if (in.drive_disagreement) return Cause::kDriveDisagreement;
  if (solver_streak_ >= params_.solver_failure_streak) return Cause::kSolverFailures;
  if (overrun_streak_ >= params_.overrun_streak) return Cause::kOverruns;
  if (storm >= static_cast<std::uint64_t>(params_.crc_storm_errors)) return Cause::kCrcStorm;
  // Ages: a NaN age (never) compares false, so it is written as "not within the timeout".
  if (!(in.imu_age_s <= params_.imu_timeout_s)) return Cause::kImuTimeout;
  if (!(in.pose_age_s <= params_.pose_timeout_s)) return Cause::kPoseTimeout;
  if (!(in.speed_age_s <= params_.speed_timeout_s)) return Cause::kSpeedTimeout;
  if (!(in.drive_age_s <= params_.drive_timeout_s)) return Cause::kDriveTimeout;
  return Cause::kNone;
}

CommandResult Supervisor::enter(Mode m, Cause cause, const SupervisorInput& in) noexcept {
  if (params_.hold_idle) return CommandResult::kHeldIdle;
  if (!d_.armed) return CommandResult::kNotArmed;
  if (!in.fall_model_loaded) return CommandResult::kNoFallModel;
  if (health_ != Cause::kNone) {
    d_.refused_by = health_;
    return CommandResult::kUnhealthy;
  }
  go(m, StopPhase::kNone, cause);
  return CommandResult::kAccepted;
}

CommandResult Supervisor::command(OperatorCommand c, const SupervisorInput& in) noexcept {
  const bool latched = d_.mode == Mode::kSafeStop;
  switch (c) {
    case OperatorCommand::kNone:
      return CommandResult::kNone;
    case OperatorCommand::kShutdown:
      shutting_down_ = true;
      if (moving()) go(Mode::kIdle, StopPhase::kBraking, Cause::kShutdown);
      return CommandResult::kAccepted;
    case OperatorCommand::kDisarm:
      d_.armed = false;
      if (moving()) go(Mode::kIdle, StopPhase::kBraking, Cause::kOperatorDisarm);
      return CommandResult::kAccepted;
    case OperatorCommand::kStop:
      if (moving()) go(Mode::kIdle, StopPhase::kBraking, Cause::kOperatorStop);
      return CommandResult::kAccepted;
    default:
      break;
  }
  if (shutting_down_) return CommandResult::kShuttingDown;
  switch (c) {
    case OperatorCommand::kArm:
      if (latched) return CommandResult::kLatched;
      d_.armed = true;
      return CommandResult::kAccepted;
    case OperatorCommand::kTrack:
    case OperatorCommand::kActive: {
      const bool track = c == OperatorCommand::kTrack;
      if (latched) return CommandResult::kLatched;
      if (d_.mode == Mode::kFallGuard) return CommandResult::kFallGuard;
      const Mode target = track ? Mode::kTrack : Mode::kActive;
      if (d_.mode == target) return CommandResult::kAccepted;
      return enter(target, track ? Cause::kOperatorTrack : Cause::kOperatorActive, in);
    }
    case OperatorCommand::kResetFault:
      if (!latched) return CommandResult::kNoFault;
      if (d_.phase != StopPhase::kReleased) return CommandResult::kStillStopping;
      go(Mode::kIdle, StopPhase::kReleased, Cause::kOperatorReset);
      d_.latched = Cause::kNone;
      return CommandResult::kAccepted;
    default:
      return CommandResult::kNone;
  }
}

void Supervisor::sessionEvents(const SupervisorInput& in) noexcept {
  switch (d_.mode) {
    case Mode::kTrack:
    case Mode::kActive:
      if (in.fall_alarm && params_.fall_guard) {
        go(Mode::kFallGuard, StopPhase::kNone, Cause::kFallAlarm);
      } else if (d_.mode == Mode::kActive && in.repetition_done) {
        go(Mode::kIdle, StopPhase::kBraking, Cause::kRepetitionDone);
      }
      break;
    case Mode::kFallGuard:
      still_s_ = in.walker_at_rest && in.patient_at_rest ? still_s_ + in.dt_s : 0.0;
      if (still_s_ >= params_.stop_hold_s)
        go(Mode::kIdle, StopPhase::kReleasing, Cause::kSessionEnded);
      break;
    default:
      break;
  }
}

void Supervisor::advanceStop(const SupervisorInput& in) noexcept {
  if (d_.phase == StopPhase::kBraking) {
    phase_s_ += in.dt_s;
    if (in.walker_at_rest || !in.can_brake || phase_s_ >= params_.stop_timeout_s) {
      d_.phase = StopPhase::kReleasing;
      phase_s_ = 0.0;
    }
  }
  if (d_.phase == StopPhase::kReleasing && in.forces_released) d_.phase = StopPhase::kReleased;
}

const SupervisorDecision& Supervisor::step(const SupervisorInput& in,
                                           OperatorCommand cmd) noexcept {
  d_.entered = false;
  d_.transitioned = false;
  d_.command = CommandResult::kNone;
  d_.refused_by = Cause::kNone;

  health_ = detectFault(in);
  // Faults stop whatever may be pushing the wheels: a moving mode, or an IDLE still braking.
  const bool pushing = moving() || (d_.mode == Mode::kIdle && d_.phase != StopPhase::kReleased);
  if (health_ != Cause::kNone && pushing) {
    go(Mode::kSafeStop, StopPhase::kBraking, health_);
    d_.latched = health_;
    d_.armed = false;
  }
  d_.command = command(cmd, in);
  results_[static_cast<std::size_t>(d_.command)] += d_.command == CommandResult::kNone ? 0 : 1;
  if (!d_.transitioned) sessionEvents(in);
  advanceStop(in);
  return d_;
}

}  // namespace walker::control
