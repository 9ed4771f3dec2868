#pragma once
// The supervisor (SPEC §8): which mode the walker is in, and what its wheels may do.
//
//   IDLE        no mode drives the wheels. Entered from a moving mode it first brakes to
//               standstill within the stop limits, then ramps the forces to zero.
//   TRACK       the prescribed path (the reference joins it from where the walker stands).
//   FALL_GUARD  a fall is predicted: follow the patient's predicted velocity; once walker and
//               patient have stood still for stop_hold_s the session ends (IDLE). It never
//               resumes the prescription by itself (paper 000 §3.3).
//   ACTIVE      active training (paper 001), chosen by the operator.
//   SAFE_STOP   a fault: brake within the stop limits, then zero force, latched until an
//               operator reset (which leads to IDLE, disarmed).
//
// The walker moves only when armed: `arm`, then `track` or `active`. A fault disarms it. The
// full transition table — state, event, guard, next state, what the wheels do — is
// docs/supervisor.md, and tests/control/test_supervisor.cpp has one test per edge.
//
// Every input has an age and a timeout; in a mode that moves the walker a stale input, a
// non-finite value anywhere, a streak of solver failures or overruns, a drive fault or a storm of
// checksum errors is a fault. In IDLE (nothing moves) the same conditions only refuse the
// commands that would start moving. Pure and allocation-free: the control cycle calls step()
// once per period with everything it measured; transitions are returned (with their cause) and
// counted, and the non-real-time side logs them.
#include <array>
#include <cstdint>
#include <string>

#include "walker/control/mode.hpp"

namespace walker::control {

/// What a mode's wheels are doing on the way to standstill (IDLE and SAFE_STOP).
enum class StopPhase : std::uint8_t {
  kNone = 0,       // a moving mode: its controller drives the wheels
  kBraking = 1,    // decelerating to standstill within the stop limits
  kReleasing = 2,  // at rest (or out of braking time): forces ramp to zero at the rate limit
  kReleased = 3,   // zero force, drives disabled
};
const char* toString(StopPhase p) noexcept;

enum class OperatorCommand : std::uint8_t {
  kNone = 0,
  kArm,
  kDisarm,
  kTrack,
  kActive,
  kStop,
  kResetFault,
  kShutdown,  // SIGTERM: a controlled stop, then the daemon exits
};
const char* toString(OperatorCommand c) noexcept;

/// Why a transition happened (telemetry column `cause`, the log, the counters).
enum class Cause : std::uint8_t {
  kNone = 0,
  kOperatorTrack,
  kOperatorActive,
  kOperatorStop,
  kOperatorDisarm,
  kOperatorReset,
  kShutdown,
  kFallAlarm,
  kSessionEnded,    // FALL_GUARD: walker and patient stood still
  kRepetitionDone,  // ACTIVE: the training repetition is over
  // Faults (→ SAFE_STOP):
  kImuTimeout,
  kSpeedTimeout,
  kPoseTimeout,
  kDriveTimeout,
  kNonFinite,
  kSolverFailures,
  kOverruns,
  kDriveFault,
  kCrcStorm,
  kDriveDisagreement,  // the drives' feedback disagrees with the camera (input_plausibility.hpp)
};
inline constexpr std::size_t kCauseCount = static_cast<std::size_t>(Cause::kDriveDisagreement) + 1;
const char* toString(Cause c) noexcept;
bool isFault(Cause c) noexcept;

/// The answer to an operator command.
enum class CommandResult : std::uint8_t {
  kNone = 0,  // no command this cycle
  kAccepted,
  kNotArmed,
  kNoFallModel,  // the safety function is missing: the walker never moves without it
  kUnhealthy,    // an input is stale or faulty (SupervisorDecision::refused_by names it)
  kLatched,      // SAFE_STOP: reset the fault first
  kFallGuard,    // a predicted fall ended the session: stop first
  kStillStopping,
  kNoFault,  // reset-fault outside SAFE_STOP
  kHeldIdle,
  kShuttingDown,
};
inline constexpr std::size_t kCommandResultCount =
    static_cast<std::size_t>(CommandResult::kShuttingDown) + 1;
const char* toString(CommandResult r) noexcept;

struct SupervisorParams {
  double imu_timeout_s = 0.1;
  double speed_timeout_s = 0.2;
  double pose_timeout_s = 0.1;
  double drive_timeout_s = 0.1;
  int solver_failure_streak = 3;
  int overrun_streak = 5;
  int crc_storm_errors = 20;  // link errors within crc_storm_window_s that are a fault
  double crc_storm_window_s = 1.0;
  bool fall_guard = true;       // false: alarms are counted, the mode does not change
  double stop_hold_s = 1.0;     // FALL_GUARD: standing still this long ends the session
  double stop_timeout_s = 3.0;  // braking lasts at most this long, then the forces are released
  bool hold_idle = false;       // never leave IDLE (walkerctl hal-check)
  /// Empty when usable, else the first problem naming the field.
  std::string validate() const;
};

/// Everything the supervisor judges, measured by the control cycle this period.
struct SupervisorInput {
  double dt_s = 0.01;
  // Ages of the inputs (s) at this cycle; +∞ when none was ever received.
  double imu_age_s = 0.0;
  double speed_age_s = 0.0;
  double pose_age_s = 0.0;
  double drive_age_s = 0.0;
  bool non_finite = false;          // an input, state or output of this cycle was NaN/Inf
  bool solver_failed = false;       // the mode's controller could not solve this cycle
  bool overrun = false;             // the loop missed its deadline this cycle
  bool drive_fault = false;         // a drive reports a fault, or the bus is off / down
  bool drive_disagreement = false;  // the drives' feedback has disagreed with the camera too long
  std::uint32_t link_errors = 0;    // new checksum / CRC errors and CAN error frames this cycle
  bool fall_alarm = false;          // FALL_PREDICTED
  bool fall_model_loaded = true;
  bool walker_at_rest = false;
  bool patient_at_rest = false;
  bool forces_released = false;  // the commanded forces are zero
  bool can_brake = true;         // a fresh velocity measurement to brake on exists
  bool repetition_done = false;  // ACTIVE: the repetition's learning memory is used up
};

struct Transition {
  Mode from = Mode::kIdle;
  Mode to = Mode::kIdle;
  Cause cause = Cause::kNone;
};

struct SupervisorDecision {
  Mode mode = Mode::kIdle;
  StopPhase phase = StopPhase::kReleased;
  bool armed = false;
  /// A mode (or a braking) began this cycle: its reference and controller start afresh.
  bool entered = false;
  bool transitioned = false;
  Transition transition;
  CommandResult command = CommandResult::kNone;
  Cause refused_by = Cause::kNone;  // with kUnhealthy: the fault the inputs showed
  Cause latched = Cause::kNone;     // SAFE_STOP: the fault that stopped the walker
};

class Supervisor {
 public:
  /// Throws std::invalid_argument naming the field for invalid parameters.
  explicit Supervisor(const SupervisorParams& params);

  /// One control period: faults first, then the operator's command, then the session's own
  /// events, then the stop phases. Allocation-free, never throws.
  const SupervisorDecision& step(const SupervisorInput& in, OperatorCommand cmd) noexcept;

  const SupervisorDecision& decision() const noexcept { return d_; }
  /// Transitions so far, by [from][to] and by cause; command results by result.
  std::uint64_t transitions(Mode from, Mode to) const noexcept;
  std::uint64_t transitionsBy(Cause c) const noexcept;
  std::uint64_t commandResults(CommandResult r) const noexcept;
  /// The fault the inputs show now (kNone when healthy), whatever the mode.
  Cause health() const noexcept { return health_; }
  const SupervisorParams& params() const noexcept { return params_; }
  /// Takes new timeouts, streaks and storm limits (a configuration reload); the mode is kept.
  void setParams(const SupervisorParams& params) noexcept;

 private:
  static constexpr int kStormBuckets = 32;  // the storm window, in slices

  Cause detectFault(const SupervisorInput& in) noexcept;
  CommandResult command(OperatorCommand c, const SupervisorInput& in) noexcept;
  CommandResult enter(Mode m, Cause cause, const SupervisorInput& in) noexcept;
  void sessionEvents(const SupervisorInput& in) noexcept;
  void advanceStop(const SupervisorInput& in) noexcept;
  void go(Mode to, StopPhase phase, Cause cause) noexcept;
  bool moving() const noexcept;

  SupervisorParams params_;
  SupervisorDecision d_;
  Cause health_ = Cause::kNone;
  bool shutting_down_ = false;
  int solver_streak_ = 0;
  int overrun_streak_ = 0;
  std::array<std::uint32_t, kStormBuckets> storm_{};
  int storm_slice_ = 0;
  double storm_slice_s_ = 0.0;
  double phase_s_ = 0.0;  // time in the current stop phase
  double still_s_ = 0.0;  // FALL_GUARD: time walker and patient have stood still
  std::array<std::uint64_t, kModeCount * kModeCount> transitions_{};
  std::array<std::uint64_t, kCauseCount> causes_{};
  std::array<std::uint64_t, kCommandResultCount> results_{};
};

}  // namespace walker::control
