// The supervisor (SPEC §8), edge by edge of docs/supervisor.md's transition table: every state
// with every event, its guard and what the wheels are told (the stop phase).
#include "walker/control/supervisor.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "alloc_counter.hpp"

namespace walker::control {
namespace {

using C = OperatorCommand;
using R = CommandResult;

/// All inputs fresh and healthy.
SupervisorInput healthy() {
  SupervisorInput in;
  in.dt_s = 0.01;
  return in;
}

struct Rig {
  explicit Rig(SupervisorParams p = {}) : sup(p) {}
  const SupervisorDecision& step(C c = C::kNone, SupervisorInput in = healthy()) {
    return sup.step(in, c);
  }
  /// IDLE → armed → `mode`.
  void enter(C mode) {
    ASSERT_EQ(step(C::kArm).command, R::kAccepted);
    ASSERT_EQ(step(mode).command, R::kAccepted);
  }
  /// A healthy cycle in which the walker stands still and the forces are zero.
  SupervisorInput still() {
    SupervisorInput in = healthy();
    in.walker_at_rest = in.patient_at_rest = in.forces_released = true;
    return in;
  }
  Supervisor sup;
};

TEST(Supervisor, StartsIdleReleasedAndDisarmed) {
  Rig r;
  const SupervisorDecision& d = r.step();
  EXPECT_EQ(d.mode, Mode::kIdle);
  EXPECT_EQ(d.phase, StopPhase::kReleased);
  EXPECT_FALSE(d.armed);
  EXPECT_FALSE(d.transitioned);
}

// --- IDLE -------------------------------------------------------------------------------------

TEST(Supervisor, IdleArmAndDisarmOnlyChangeTheArmedFlag) {
  Rig r;
  EXPECT_EQ(r.step(C::kArm).command, R::kAccepted);
  EXPECT_TRUE(r.sup.decision().armed);
  EXPECT_FALSE(r.sup.decision().transitioned);
  EXPECT_EQ(r.step(C::kDisarm).command, R::kAccepted);
  EXPECT_FALSE(r.sup.decision().armed);
  EXPECT_EQ(r.sup.decision().mode, Mode::kIdle);
}

TEST(Supervisor, IdleTrackWhenArmedWithAFallModelAndFreshInputsEntersTrack) {
  Rig r;
  r.step(C::kArm);
  const SupervisorDecision& d = r.step(C::kTrack);
  EXPECT_EQ(d.command, R::kAccepted);
  EXPECT_EQ(d.mode, Mode::kTrack);
  EXPECT_EQ(d.phase, StopPhase::kNone);
  EXPECT_TRUE(d.entered);
  EXPECT_TRUE(d.transitioned);
  EXPECT_EQ(d.transition.from, Mode::kIdle);
  EXPECT_EQ(d.transition.cause, Cause::kOperatorTrack);
  EXPECT_EQ(r.sup.transitions(Mode::kIdle, Mode::kTrack), 1u);
  EXPECT_EQ(r.sup.transitionsBy(Cause::kOperatorTrack), 1u);
}

TEST(Supervisor, IdleActiveWhenArmedEntersActive) {
  Rig r;
  r.step(C::kArm);
  EXPECT_EQ(r.step(C::kActive).mode, Mode::kActive);
  EXPECT_EQ(r.sup.decision().transition.cause, Cause::kOperatorActive);
}

TEST(Supervisor, IdleTrackOrActiveWithoutArmIsRefused) {
  Rig r;
  EXPECT_EQ(r.step(C::kTrack).command, R::kNotArmed);
  EXPECT_EQ(r.step(C::kActive).command, R::kNotArmed);
  EXPECT_EQ(r.sup.decision().mode, Mode::kIdle);
  EXPECT_EQ(r.sup.commandResults(R::kNotArmed), 2u);
}

TEST(Supervisor, WithoutTheFallModelTheWalkerNeverMoves) {
  Rig r;
  SupervisorInput in = healthy();
  in.fall_model_loaded = false;
  r.step(C::kArm, in);
  EXPECT_EQ(r.step(C::kTrack, in).command, R::kNoFallModel);
  EXPECT_EQ(r.step(C::kActive, in).command, R::kNoFallModel);
  EXPECT_EQ(r.sup.decision().mode, Mode::kIdle);
}

TEST(Supervisor, EachStaleInputRefusesTheStartAndIsNamed) {
  const double inf = std::numeric_limits<double>::infinity();
  const std::pair<double SupervisorInput::*, Cause> inputs[] = {
      {&SupervisorInput::imu_age_s, Cause::kImuTimeout},
      {&SupervisorInput::speed_age_s, Cause::kSpeedTimeout},
      {&SupervisorInput::pose_age_s, Cause::kPoseTimeout},
      {&SupervisorInput::drive_age_s, Cause::kDriveTimeout}};
  for (const auto& [field, cause] : inputs) {
    for (const double age : {0.5, inf}) {  // late, and never received
      Rig r;
      SupervisorInput in = healthy();
      in.*field = age;
      r.step(C::kArm, in);
      const SupervisorDecision& d = r.step(C::kTrack, in);
      EXPECT_EQ(d.command, R::kUnhealthy) << toString(cause);
      EXPECT_EQ(d.refused_by, cause);
      EXPECT_EQ(d.mode, Mode::kIdle);
      EXPECT_EQ(r.sup.health(), cause);
    }
  }
}

TEST(Supervisor, AnInputJustWithinItsTimeoutIsFresh) {
  SupervisorParams p;
  Rig r(p);
  SupervisorInput in = healthy();
  in.imu_age_s = p.imu_timeout_s;
  in.speed_age_s = p.speed_timeout_s;
  in.pose_age_s = p.pose_timeout_s;
  in.drive_age_s = p.drive_timeout_s;
  r.step(C::kArm, in);
  EXPECT_EQ(r.step(C::kTrack, in).mode, Mode::kTrack);
}

TEST(Supervisor, IdleReleasedFaultsOnlyShowInTheHealthNothingLatches) {
  Rig r;
  SupervisorInput in = healthy();
  in.drive_fault = true;
  const SupervisorDecision& d = r.step(C::kNone, in);
  EXPECT_EQ(d.mode, Mode::kIdle);
  EXPECT_FALSE(d.transitioned);
  EXPECT_EQ(r.sup.health(), Cause::kDriveFault);
  EXPECT_EQ(r.step().mode, Mode::kIdle);
  EXPECT_EQ(r.sup.health(), Cause::kNone);
}

TEST(Supervisor, IdleStopAndResetAreHarmless) {
  Rig r;
  EXPECT_EQ(r.step(C::kStop).command, R::kAccepted);
  EXPECT_EQ(r.step(C::kResetFault).command, R::kNoFault);
  EXPECT_FALSE(r.sup.decision().transitioned);
}

TEST(Supervisor, HeldInIdleRefusesEveryStart) {
  SupervisorParams p;
  p.hold_idle = true;
  Rig r(p);
  r.step(C::kArm);
  EXPECT_EQ(r.step(C::kTrack).command, R::kHeldIdle);
  EXPECT_EQ(r.step(C::kActive).command, R::kHeldIdle);
  EXPECT_EQ(r.sup.decision().mode, Mode::kIdle);
}

// --- TRACK ------------------------------------------------------------------------------------

TEST(Supervisor, TrackFallAlarmEntersFallGuard) {
  Rig r;
  r.enter(C::kTrack);
  SupervisorInput in = healthy();
  in.fall_alarm = true;
  const SupervisorDecision& d = r.step(C::kNone, in);
  EXPECT_EQ(d.mode, Mode::kFallGuard);
  EXPECT_EQ(d.transition.cause, Cause::kFallAlarm);
  EXPECT_EQ(d.phase, StopPhase::kNone);
  EXPECT_TRUE(d.entered);
}

TEST(Supervisor, WithFallGuardOffAnAlarmIsCountedButTheModeStays) {
  SupervisorParams p;
  p.fall_guard = false;
  Rig r(p);
  r.enter(C::kTrack);
  SupervisorInput in = healthy();
  in.fall_alarm = true;
  EXPECT_EQ(r.step(C::kNone, in).mode, Mode::kTrack);
}

TEST(Supervisor, TrackToActiveAndBack) {
  Rig r;
  r.enter(C::kTrack);
  EXPECT_EQ(r.step(C::kActive).mode, Mode::kActive);
  EXPECT_TRUE(r.sup.decision().entered);
  EXPECT_EQ(r.step(C::kTrack).mode, Mode::kTrack);
  EXPECT_EQ(r.step(C::kTrack).command, R::kAccepted);  // already there: nothing happens
  EXPECT_FALSE(r.sup.decision().transitioned);
}

TEST(Supervisor, TrackStopDisarmAndShutdownBrakeIntoIdle) {
  const std::pair<C, Cause> ends[] = {{C::kStop, Cause::kOperatorStop},
                                      {C::kDisarm, Cause::kOperatorDisarm},
                                      {C::kShutdown, Cause::kShutdown}};
  for (const auto& [c, cause] : ends) {
    Rig r;
    r.enter(C::kTrack);
    const SupervisorDecision& d = r.step(c);
    EXPECT_EQ(d.mode, Mode::kIdle) << toString(c);
    EXPECT_EQ(d.phase, StopPhase::kBraking);
    EXPECT_EQ(d.transition.cause, cause);
    EXPECT_EQ(d.armed, c != C::kDisarm);
  }
}

TEST(Supervisor, EveryFaultInAMovingModeBrakesIntoALatchedSafeStop) {
  struct Case {
    const char* what;
    void (*spoil)(SupervisorInput&);
    Cause cause;
  };
  const Case cases[] = {
      {"non-finite", [](SupervisorInput& in) { in.non_finite = true; }, Cause::kNonFinite},
      {"drive fault", [](SupervisorInput& in) { in.drive_fault = true; }, Cause::kDriveFault},
      {"imu", [](SupervisorInput& in) { in.imu_age_s = 1.0; }, Cause::kImuTimeout},
      {"speed", [](SupervisorInput& in) { in.speed_age_s = 1.0; }, Cause::kSpeedTimeout},
      {"pose", [](SupervisorInput& in) { in.pose_age_s = 1.0; }, Cause::kPoseTimeout},
      {"drives", [](SupervisorInput& in) { in.drive_age_s = 1.0; }, Cause::kDriveTimeout}};
  for (const C mode : {C::kTrack, C::kActive}) {
    for (const Case& c : cases) {
      Rig r;
      r.enter(mode);
      SupervisorInput in = healthy();
      c.spoil(in);
      const SupervisorDecision& d = r.step(C::kNone, in);
      EXPECT_EQ(d.mode, Mode::kSafeStop) << c.what;
      EXPECT_EQ(d.phase, StopPhase::kBraking) << c.what;
      EXPECT_EQ(d.latched, c.cause) << c.what;
      EXPECT_EQ(d.transition.cause, c.cause) << c.what;
      EXPECT_FALSE(d.armed) << c.what;
      EXPECT_EQ(r.sup.transitionsBy(c.cause), 1u) << c.what;
    }
  }
}

TEST(Supervisor, SolverFailuresStopTheWalkerOnlyAsAStreak) {
  SupervisorParams p;
  p.solver_failure_streak = 3;
  Rig r(p);
  r.enter(C::kTrack);
  SupervisorInput bad = healthy();
  bad.solver_failed = true;
  r.step(C::kNone, bad);
  r.step(C::kNone, bad);
  r.step();  // a good cycle breaks the streak
  r.step(C::kNone, bad);
  EXPECT_EQ(r.step(C::kNone, bad).mode, Mode::kTrack);
  EXPECT_EQ(r.step(C::kNone, bad).mode, Mode::kSafeStop);  // the third in a row
  EXPECT_EQ(r.sup.decision().latched, Cause::kSolverFailures);
}

TEST(Supervisor, OverrunsStopTheWalkerOnlyAsAStreak) {
  SupervisorParams p;
  p.overrun_streak = 5;
  Rig r(p);
  r.enter(C::kTrack);
  SupervisorInput late = healthy();
  late.overrun = true;
  for (int i = 0; i < 4; ++i)
    EXPECT_EQ(r.step(C::kNone, late).mode, Mode::kTrack) << i;
  EXPECT_EQ(r.step(C::kNone, late).mode, Mode::kSafeStop);
  EXPECT_EQ(r.sup.decision().latched, Cause::kOverruns);
}

TEST(Supervisor, ACrcStormIsCountedOverItsSlidingWindow) {
  SupervisorParams p;
  p.crc_storm_errors = 20;
  p.crc_storm_window_s = 1.0;
  Rig r(p);
  r.enter(C::kTrack);
  SupervisorInput errors = healthy();
  errors.link_errors = 1;
  // One error every cycle for 19 cycles: below the limit; 2 s later they have slid out.
  for (int i = 0; i < 19; ++i)
    ASSERT_EQ(r.step(C::kNone, errors).mode, Mode::kTrack) << i;
  for (int i = 0; i < 200; ++i)
    r.step();
  for (int i = 0; i < 19; ++i)
    ASSERT_EQ(r.step(C::kNone, errors).mode, Mode::kTrack) << i;
  // The 20th within the window is the storm.
  EXPECT_EQ(r.step(C::kNone, errors).mode, Mode::kSafeStop);
  EXPECT_EQ(r.sup.decision().latched, Cause::kCrcStorm);
}

TEST(Supervisor, AFaultAndACommandInOneCycleTheFaultWins) {
  Rig r;
  r.enter(C::kTrack);
  SupervisorInput in = healthy();
  in.non_finite = true;
  const SupervisorDecision& d = r.step(C::kActive, in);
  EXPECT_EQ(d.mode, Mode::kSafeStop);
  EXPECT_EQ(d.command, R::kLatched);
}

// --- ACTIVE -----------------------------------------------------------------------------------

TEST(Supervisor, ActiveFallAlarmEntersFallGuard) {
  Rig r;
  r.enter(C::kActive);
  SupervisorInput in = healthy();
  in.fall_alarm = true;
  EXPECT_EQ(r.step(C::kNone, in).mode, Mode::kFallGuard);
}

TEST(Supervisor, ActiveEndsWithTheRepetitionByBraking) {
  Rig r;
  r.enter(C::kActive);
  SupervisorInput in = healthy();
  in.repetition_done = true;
  const SupervisorDecision& d = r.step(C::kNone, in);
  EXPECT_EQ(d.mode, Mode::kIdle);
  EXPECT_EQ(d.phase, StopPhase::kBraking);
  EXPECT_EQ(d.transition.cause, Cause::kRepetitionDone);
}

// --- FALL_GUARD -------------------------------------------------------------------------------

TEST(Supervisor, FallGuardEndsTheSessionOnceBothHaveStoodStillLongEnough) {
  SupervisorParams p;
  p.stop_hold_s = 1.0;
  Rig r(p);
  r.enter(C::kTrack);
  SupervisorInput alarm = healthy();
  alarm.fall_alarm = true;
  r.step(C::kNone, alarm);
  ASSERT_EQ(r.sup.decision().mode, Mode::kFallGuard);
  SupervisorInput still = r.still();
  still.forces_released = false;
  for (int i = 0; i < 50; ++i)
    r.step(C::kNone, still);
  r.step();  // the patient moved: the hold starts again
  for (int i = 0; i < 99; ++i)
    ASSERT_EQ(r.step(C::kNone, still).mode, Mode::kFallGuard) << i;
  const SupervisorDecision& d = r.step(C::kNone, still);
  EXPECT_EQ(d.mode, Mode::kIdle);
  EXPECT_EQ(d.phase, StopPhase::kReleasing);  // at rest already: no braking, forces to zero
  EXPECT_EQ(d.transition.cause, Cause::kSessionEnded);
  EXPECT_EQ(r.step(C::kNone, r.still()).phase, StopPhase::kReleased);
}

TEST(Supervisor, FallGuardNeverResumesThePrescriptionByItself) {
  Rig r;
  r.enter(C::kTrack);
  SupervisorInput alarm = healthy();
  alarm.fall_alarm = true;
  r.step(C::kNone, alarm);
  EXPECT_EQ(r.step(C::kTrack).command, R::kFallGuard);
  EXPECT_EQ(r.step(C::kActive).command, R::kFallGuard);
  EXPECT_EQ(r.sup.decision().mode, Mode::kFallGuard);
  EXPECT_EQ(r.step(C::kStop).mode, Mode::kIdle);  // the operator may end it
}

TEST(Supervisor, FallGuardFaultStopsSafely) {
  Rig r;
  r.enter(C::kTrack);
  SupervisorInput in = healthy();
  in.fall_alarm = true;
  r.step(C::kNone, in);
  in.speed_age_s = 1.0;  // the patient's speed, which FALL_GUARD follows, goes stale
  EXPECT_EQ(r.step(C::kNone, in).mode, Mode::kSafeStop);
  EXPECT_EQ(r.sup.decision().latched, Cause::kSpeedTimeout);
}

// --- Stop phases ------------------------------------------------------------------------------

TEST(Supervisor, BrakingEndsAtRestThenTheForcesAreReleased) {
  Rig r;
  r.enter(C::kTrack);
  r.step(C::kStop);
  ASSERT_EQ(r.sup.decision().phase, StopPhase::kBraking);
  EXPECT_EQ(r.step().phase, StopPhase::kBraking);
  SupervisorInput at_rest = healthy();
  at_rest.walker_at_rest = true;
  EXPECT_EQ(r.step(C::kNone, at_rest).phase, StopPhase::kReleasing);
  EXPECT_EQ(r.step(C::kNone, at_rest).phase, StopPhase::kReleasing);  // forces still non-zero
  at_rest.forces_released = true;
  EXPECT_EQ(r.step(C::kNone, at_rest).phase, StopPhase::kReleased);
  EXPECT_EQ(r.sup.decision().mode, Mode::kIdle);
}

TEST(Supervisor, BrakingIsBoundedInTime) {
  SupervisorParams p;
  p.stop_timeout_s = 0.5;
  Rig r(p);
  r.enter(C::kTrack);
  r.step(C::kStop);
  for (int i = 0; i < 48; ++i)
    ASSERT_EQ(r.step().phase, StopPhase::kBraking) << i;
  EXPECT_EQ(r.step().phase, StopPhase::kReleasing);
}

TEST(Supervisor, WithoutAVelocityToBrakeOnTheForcesAreReleasedAtOnce) {
  Rig r;
  r.enter(C::kTrack);
  SupervisorInput blind = healthy();
  blind.pose_age_s = 1.0;   // the camera went: SAFE_STOP
  blind.can_brake = false;  // and the wheels report nothing either
  EXPECT_EQ(r.step(C::kNone, blind).phase, StopPhase::kReleasing);
  EXPECT_EQ(r.sup.decision().mode, Mode::kSafeStop);
}

TEST(Supervisor, AFaultWhileIdleIsBrakingLatchesSafeStop) {
  Rig r;
  r.enter(C::kTrack);
  r.step(C::kStop);
  SupervisorInput in = healthy();
  in.drive_fault = true;
  EXPECT_EQ(r.step(C::kNone, in).mode, Mode::kSafeStop);
  EXPECT_EQ(r.sup.decision().latched, Cause::kDriveFault);
}

// --- SAFE_STOP --------------------------------------------------------------------------------

TEST(Supervisor, SafeStopLatchesUntilAResetAfterTheForcesAreReleased) {
  Rig r;
  r.enter(C::kTrack);
  SupervisorInput fault = healthy();
  fault.non_finite = true;
  r.step(C::kNone, fault);
  EXPECT_EQ(r.step(C::kArm).command, R::kLatched);
  EXPECT_EQ(r.step(C::kTrack).command, R::kLatched);
  EXPECT_EQ(r.step(C::kActive).command, R::kLatched);
  EXPECT_EQ(r.step(C::kResetFault).command, R::kStillStopping);
  EXPECT_EQ(r.step(C::kStop).command, R::kAccepted);  // stopping a stopped walker: fine
  EXPECT_FALSE(r.sup.decision().transitioned);
  r.step(C::kNone, r.still());  // braking → releasing
  r.step(C::kNone, r.still());  // releasing → released
  ASSERT_EQ(r.sup.decision().phase, StopPhase::kReleased);
  const SupervisorDecision& d = r.step(C::kResetFault);
  EXPECT_EQ(d.command, R::kAccepted);
  EXPECT_EQ(d.mode, Mode::kIdle);
  EXPECT_EQ(d.phase, StopPhase::kReleased);
  EXPECT_EQ(d.transition.cause, Cause::kOperatorReset);
  EXPECT_EQ(d.latched, Cause::kNone);
  EXPECT_FALSE(d.armed);  // re-arm, then start again
  EXPECT_EQ(r.step(C::kTrack).command, R::kNotArmed);
}

TEST(Supervisor, ALaterFaultDoesNotChangeTheLatchedCause) {
  Rig r;
  r.enter(C::kTrack);
  SupervisorInput in = healthy();
  in.imu_age_s = 1.0;
  r.step(C::kNone, in);
  in.drive_fault = true;
  r.step(C::kNone, in);
  EXPECT_EQ(r.sup.decision().latched, Cause::kImuTimeout);
  EXPECT_EQ(r.sup.transitions(Mode::kTrack, Mode::kSafeStop), 1u);
}

TEST(Supervisor, AfterShutdownOnlyStoppingIsAccepted) {
  Rig r;
  r.step(C::kShutdown);
  EXPECT_EQ(r.step(C::kArm).command, R::kShuttingDown);
  EXPECT_EQ(r.step(C::kTrack).command, R::kShuttingDown);
  EXPECT_EQ(r.step(C::kStop).command, R::kAccepted);
}

TEST(Supervisor, BadParametersAreRefusedByName) {
  SupervisorParams p;
  p.pose_timeout_s = 0.0;
  EXPECT_THROW(Supervisor{p}, std::invalid_argument);
  p = {};
  p.solver_failure_streak = 0;
  EXPECT_NE(p.validate().find("solver_failure_streak"), std::string::npos);
}

TEST(Supervisor, AStepAllocatesNothing) {
  Rig r;
  r.enter(C::kTrack);
  test::AllocationCounter count;
  SupervisorInput in = healthy();
  for (int i = 0; i < 10000; ++i) {
    in.link_errors = static_cast<std::uint32_t>(i % 2);
    r.step(i % 100 == 0 ? C::kActive : C::kNone, in);
  }
  EXPECT_EQ(count.count(), 0u);
}

}  // namespace
}  // namespace walker::control
