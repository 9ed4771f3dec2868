// The control cycle (SPEC §2): allocation-free over 100 000 cycles of the real loop, no system
// call and no lock in 20 000 of them, the
// supervisor's faults as the cycle detects them, controlled stops within the stop limits, a
// non-finite input never reaching the wheels, the IMU's samples spaced back to its own rhythm.
#include "walker/cycle/control_cycle.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <numbers>
#include <thread>

#include <unistd.h>

#include "alloc_counter.hpp"
#include "rt_probe.hpp"
#include "walker/app/control_loop.hpp"
#include "walker/app/cycle_setup.hpp"
#include "walker/app/scenario.hpp"
#include "walker/app/sim_session.hpp"
#include "walker/hal/sim_hal.hpp"

namespace walker::cycle {
namespace {

using control::Cause;
using control::Mode;
using control::OperatorCommand;
using control::StopPhase;

const std::string kConfig = std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml";

app::WalkerConfig config(const std::vector<std::string>& overrides = {}) {
  return app::loadConfig(kConfig, overrides);
}

/// A walker standing still, every input fresh, fed to the cycle by hand (no plant): the pure
/// cycle's reactions, cycle by cycle.
class Bench {
 public:
  explicit Bench(const std::vector<std::string>& overrides = {})
      : cycle_(std::make_unique<ControlCycle>(app::makeCycleSetup(config(overrides), kConfig))) {}

  /// One cycle 10 ms after the last, with `spoil` applied to the fresh inputs.
  const CycleOutput& step(OperatorCommand c = OperatorCommand::kNone,
                          const std::function<void(CycleInput&)>& spoil = {}) {
    t_ += 10'000'000;
    for (int i = 0; i < 4; ++i) {
      imu_[static_cast<std::size_t>(i)].t_ns = t_;
      imu_[static_cast<std::size_t>(i)].accel_mps2 = Vec3(0.0, 0.0, 9.81);
    }
    in_ = CycleInput{};
    in_.deadline_ns = in_.now_ns = t_;
    in_.imu = std::span<const msg::ImuSample>(imu_.data(), 4);
    in_.speed = {t_, Vec3::Zero()};
    in_.pose = {t_, Vec3(20.0, 0.0, 0.7853981633974483), Vec3::Zero()};
    in_.drives.feedback_ns = t_;
    in_.command = c;
    if (spoil) spoil(in_);
    return cycle_->step(in_);
  }
  ControlCycle& cycle() { return *cycle_; }

 private:
  std::unique_ptr<ControlCycle> cycle_;
  std::int64_t t_ = 0;
  std::array<msg::ImuSample, 4> imu_{};
  CycleInput in_;
};

TEST(ControlCycle, ArmedAndHealthyItEntersTrackAndDrives) {
  Bench b;
  EXPECT_EQ(b.step(OperatorCommand::kArm).decision.command, control::CommandResult::kAccepted);
  const CycleOutput& out = b.step(OperatorCommand::kTrack);
  EXPECT_EQ(out.decision.mode, Mode::kTrack);
  EXPECT_TRUE(out.enable);
  EXPECT_EQ(out.record.mode, static_cast<std::uint8_t>(Mode::kTrack));
  EXPECT_EQ(out.record.imu_samples, 4);
  EXPECT_EQ(out.record.pose_age_s, 0.0);
}

TEST(ControlCycle, ANonFiniteInputStopsTheWalkerAndNeverReachesTheWheels) {
  Bench b;
  b.step(OperatorCommand::kArm);
  b.step(OperatorCommand::kTrack);
  for (int i = 0; i < 100; ++i)
    b.step();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::function<void(CycleInput&)> spoilers[] = {
      [&](CycleInput& in) { in.pose.pose.x() = nan; },
      [&](CycleInput& in) { in.pose.velocity.z() = nan; },
      [&](CycleInput& in) { in.speed.velocity.y() = nan; },
      [&](CycleInput& in) { in.drives.wheel_speed_mps[2] = nan; }};
  for (const auto& spoil : spoilers) {
    Bench c;
    c.step(OperatorCommand::kArm);
    c.step(OperatorCommand::kTrack);
    for (int i = 0; i < 50; ++i)
      c.step();
    const CycleOutput& out = c.step(OperatorCommand::kNone, spoil);
    EXPECT_EQ(out.decision.mode, Mode::kSafeStop);  // detected in the same cycle
    EXPECT_EQ(out.decision.latched, Cause::kNonFinite);
    EXPECT_TRUE(out.force_n.allFinite());
  }
}

TEST(ControlCycle, AnInputThatStopsArrivingIsATimeoutWithinACycleOfItsLimit) {
  Bench b;
  b.step(OperatorCommand::kArm);
  b.step(OperatorCommand::kTrack);
  // The camera's last sample is at the next cycle; pose_timeout_s = 0.1 s = 10 cycles.
  std::int64_t frozen = -1;
  int cycles = 0;
  while (b.cycle().output().decision.mode == Mode::kTrack && cycles < 100) {
    b.step(OperatorCommand::kNone, [&](CycleInput& in) {
      if (frozen < 0) frozen = in.pose.t_ns;
      in.pose.t_ns = frozen;
    });
    ++cycles;
  }
  EXPECT_EQ(b.cycle().output().decision.latched, Cause::kPoseTimeout);
  // Ages 0.00 … 0.10 s are within the timeout; the 12th cycle (0.11 s) is not.
  EXPECT_EQ(cycles, 12);
}

/// The rim speeds the drives report for the bench's walker (heading π/4) moving at `v`.
Vec4 rimSpeedsAt(const Vec3& v) {
  static const model::RobotModel model(config().robot);
  return model.rimSpeeds(v, 0.7853981633974483);
}

/// The walker moving at 0.3 m/s along x (as the camera and the drives say), the patient at
/// `patient_vx`.
std::function<void(CycleInput&)> moving(double patient_vx) {
  return [patient_vx](CycleInput& in) {
    in.pose.velocity = Vec3(0.3, 0.0, 0.0);
    in.drives.wheel_speed_mps = rimSpeedsAt(in.pose.velocity);
    in.speed.velocity = Vec3(patient_vx, 0.0, 0.0);
  };
}

/// Arms, enters TRACK, then steps with the patient at `patient_vx` behind the moving walker
/// until TRACK ends or `limit` cycles have passed; returns the cycles stepped.
int trackUntilItEnds(Bench& b, double patient_vx, int limit) {
  b.step(OperatorCommand::kArm);
  b.step(OperatorCommand::kTrack);
  int cycles = 0;
  while (b.cycle().output().decision.mode == Mode::kTrack && cycles < limit) {
    b.step(OperatorCommand::kNone, moving(patient_vx));
    ++cycles;
  }
  return cycles;
}

TEST(ControlCycle, AOneSampleCameraJumpIsRefusedCountedAndTrackGoesOn) {
  Bench b;
  b.step(OperatorCommand::kArm);
  b.step(OperatorCommand::kTrack);
  for (int i = 0; i < 20; ++i)
    b.step();
  const CycleOutput& out =
      b.step(OperatorCommand::kNone, [](CycleInput& in) { in.pose.pose.x() += 0.5; });
  EXPECT_EQ(out.decision.mode, Mode::kTrack);
  EXPECT_EQ(b.cycle().posesRefused(), 1u);
  EXPECT_DOUBLE_EQ(out.record.measured_pose.x(), 20.0);  // the last plausible pose
  EXPECT_NEAR(out.record.pose_age_s, 0.01, 1e-12);       // ... one cycle old
  EXPECT_EQ(b.step().record.pose_age_s, 0.0);            // the next sample is plausible
  EXPECT_EQ(b.cycle().output().decision.mode, Mode::kTrack);
}

TEST(ControlCycle, ACameraThatStaysTurnedEndsInThePoseTimeoutAndIsNotTrustedWhileStopping) {
  Bench b;
  b.step(OperatorCommand::kArm);
  b.step(OperatorCommand::kTrack);
  for (int i = 0; i < 20; ++i)
    b.step();
  const auto turned = [](CycleInput& in) { in.pose.pose.z() += std::numbers::pi / 2.0; };
  int cycles = 0;
  while (b.cycle().output().decision.mode == Mode::kTrack && cycles < 100) {
    b.step(OperatorCommand::kNone, turned);
    ++cycles;
  }
  // pose_timeout_s = 0.1 s: ages 0.01 ... 0.10 are fresh, the 11th refusal is the timeout.
  EXPECT_EQ(cycles, 11);
  EXPECT_EQ(b.cycle().output().decision.latched, Cause::kPoseTimeout);
  for (int i = 0; i < 50; ++i)
    b.step(OperatorCommand::kNone, turned);
  EXPECT_NEAR(b.cycle().output().record.measured_pose.z(), 0.7853981633974483, 1e-12);
  EXPECT_EQ(b.cycle().posesRefused(), 61u);
}

TEST(ControlCycle, TheFirstPoseAfterAStaleOneIsAcceptedOutsideSafeStop) {
  Bench b;  // IDLE: the camera goes away, comes back 1 m on (the walker was pushed)
  b.step();
  std::int64_t last = 0;
  for (int i = 0; i < 20; ++i)
    b.step(OperatorCommand::kNone, [&](CycleInput& in) {
      if (last == 0) last = in.pose.t_ns;
      in.pose.t_ns = last;
    });
  const CycleOutput& out =
      b.step(OperatorCommand::kNone, [](CycleInput& in) { in.pose.pose.x() += 1.0; });
  EXPECT_EQ(b.cycle().posesRefused(), 0u);
  EXPECT_DOUBLE_EQ(out.record.measured_pose.x(), 21.0);
}

TEST(ControlCycle, DriveFeedbackThatDisagreesWithTheCameraStopsTheWalker) {
  const auto wheels = [](const Vec4& reported) {
    return [reported](CycleInput& in) {
      moving(0.3)(in);  // walker and patient at 0.3 m/s
      in.drives.wheel_speed_mps = reported;
    };
  };
  const Vec4 agreeing = rimSpeedsAt(Vec3(0.3, 0.0, 0.0));
  Bench b;
  b.step(OperatorCommand::kArm);
  b.step(OperatorCommand::kTrack);
  for (int i = 0; i < 200; ++i)  // the wheels agree with the camera: nothing happens
    ASSERT_EQ(b.step(OperatorCommand::kNone, wheels(agreeing)).decision.mode, Mode::kTrack);
  EXPECT_NEAR(b.cycle().driveDisagreementMps(), 0.0, 1e-12);
  // Frozen at half the speed: 0.106 m/s off on wheels 2 and 4; the 21st cycle (0.21 s) stops.
  int cycles = 0;
  while (b.cycle().output().decision.mode == Mode::kTrack && cycles < 100) {
    b.step(OperatorCommand::kNone, wheels(0.5 * agreeing));
    ++cycles;
  }
  EXPECT_EQ(cycles, 21);
  EXPECT_EQ(b.cycle().output().decision.latched, Cause::kDriveDisagreement);
}

TEST(ControlCycle, InjectedSolverFailuresBelowTheStreakKeepTrackAtTheStreakStop) {
  Bench b;
  b.step(OperatorCommand::kArm);
  b.step(OperatorCommand::kTrack);
  for (int i = 0; i < 20; ++i)
    b.step();
  b.cycle().mpc().failNextSolves(2);  // supervisor.solver_failure_streak = 3
  for (int i = 0; i < 2; ++i)
    EXPECT_EQ(b.step().record.control_status, 2) << i;
  for (int i = 0; i < 10; ++i)
    EXPECT_EQ(b.step().decision.mode, Mode::kTrack);
  EXPECT_EQ(b.cycle().solverFailures(), 2u);
  b.cycle().mpc().failNextSolves(3);
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(b.step().decision.mode, Mode::kTrack) << i;  // the third failure is this cycle's
  const CycleOutput& out = b.step();  // ... which the supervisor judges at the next
  EXPECT_EQ(out.decision.mode, Mode::kSafeStop);
  EXPECT_EQ(out.decision.latched, Cause::kSolverFailures);
}

TEST(ControlCycle, APatientWhoStopsBehindAMovingWalkerEntersFallGuardOnHisLag) {
  Bench b({"trigger.speed_gap_mps=0.0"});  // the lag alone
  // 3 mm more lag per cycle: trigger.displacement_m = 0.10 m is passed on the 34th cycle.
  const int cycles = trackUntilItEnds(b, 0.0, 100);
  const CycleOutput& out = b.cycle().output();
  EXPECT_EQ(out.decision.mode, Mode::kFallGuard);
  EXPECT_EQ(out.decision.transition.cause, Cause::kFallAlarm);
  EXPECT_EQ(cycles, 34);
  EXPECT_EQ(out.record.fall_alarm, control::kSourceDisplacement);
  EXPECT_NEAR(b.cycle().trigger().lag(), 0.102, 1e-9);
}

TEST(ControlCycle, APatientWhoStopsBehindAMovingWalkerEntersFallGuardOnTheSpeedGapFirst) {
  Bench b({"trigger.speed_gap_mps=0.10"});  // off in the shipped configuration
  // 0.3 m/s behind, low-passed over 0.3 s: beyond trigger.speed_gap_mps = 0.1 m/s after
  // 0.3 s · ln(3/2) ≈ 0.12 s, long before the lag's 0.10 m.
  const int cycles = trackUntilItEnds(b, 0.0, 100);
  const CycleOutput& out = b.cycle().output();
  EXPECT_EQ(out.decision.mode, Mode::kFallGuard);
  EXPECT_EQ(out.record.fall_alarm, control::kSourceSpeedGap);
  EXPECT_GE(cycles, 12);
  EXPECT_LE(cycles, 14);
}

TEST(ControlCycle, APatientWhoKeepsPaceNeitherTriggersNorSlowsThePrescription) {
  Bench b;
  b.step(OperatorCommand::kArm);
  b.step(OperatorCommand::kTrack);
  for (int k = 0; k < 1000; ++k)
    EXPECT_EQ(b.step(OperatorCommand::kNone, moving(0.3)).decision.mode, Mode::kTrack);
  EXPECT_EQ(b.cycle().pacing().rate(), 1.0);
  EXPECT_EQ(b.cycle().output().record.fall_alarm, 0);
}

TEST(ControlCycle, TheTrackReferenceWaitsForALaggingPatient) {
  Bench b({"trigger.displacement_m=0.0", "trigger.speed_gap_mps=0.0"});  // the pacing alone
  b.step(OperatorCommand::kArm);
  b.step(OperatorCommand::kTrack);
  for (int k = 0; k < 100; ++k)
    b.step(OperatorCommand::kNone, moving(0.3));
  const double tau = b.cycle().pacing().pathTime();
  // 0.1 m/s slower: the lag passes wait_start (0.05 m) after 0.5 s and wait_full (0.15 m) after
  // 1.5 s; from then on the prescription's clock stands still.
  for (int k = 0; k < 200; ++k)
    b.step(OperatorCommand::kNone, moving(0.2));
  EXPECT_EQ(b.cycle().pacing().rate(), 0.0);
  const double held = b.cycle().pacing().pathTime();
  EXPECT_LT(held - tau, 1.5);  // it advanced less than the 2 s of wall clock
  for (int k = 0; k < 100; ++k)
    b.step(OperatorCommand::kNone, moving(0.2));
  EXPECT_EQ(b.cycle().pacing().pathTime(), held);
  EXPECT_EQ(b.cycle().output().record.ref_velocity.head<2>().norm(), 0.0);
  EXPECT_EQ(b.cycle().output().decision.mode, Mode::kTrack);
}

TEST(ControlCycle, InActiveTheLagPacesButDoesNotEndTheSession) {
  Bench b;
  b.step(OperatorCommand::kArm);
  b.step(OperatorCommand::kActive);
  for (int k = 0; k < 200; ++k)
    b.step(OperatorCommand::kNone, moving(0.0));
  EXPECT_EQ(b.cycle().output().decision.mode, Mode::kActive);
  EXPECT_NE(b.cycle().output().record.fall_alarm & control::kSourceDisplacement, 0);
  EXPECT_EQ(b.cycle().pacing().rate(), 0.0);
}

// Issue 21: CAUTION (here from its lag source, so that the test does not depend on the trained
// model) eases the reference within the pacing's CAUTION rate and the force limits, and the
// prescription comes back after it the same way.
TEST(ControlCycle, CautionEasesTheWalkerAndThePrescriptionResumesWithinTheLimits) {
  Bench b({"caution.lstm=false", "caution.lag_m=0.03", "caution.min_dwell_s=0.5",
           "trigger.speed_gap_mps=0.0"});
  b.step(OperatorCommand::kArm);
  b.step(OperatorCommand::kTrack);
  const app::WalkerConfig c = config();
  const double dt = 0.01, step_n = c.limits.max_rate_nps * dt + 1e-9;
  Vec4 last_f = b.cycle().output().force_n;
  double last_rate = b.cycle().pacing().rate();
  int caution_cycles = 0, entries = 0;
  bool was = false;
  auto cycle = [&](double patient_vx) {
    const CycleOutput& out = b.step(OperatorCommand::kNone, moving(patient_vx));
    EXPECT_LE((out.force_n - last_f).cwiseAbs().maxCoeff(), step_n);
    EXPECT_LE(out.force_n.cwiseAbs().maxCoeff(), c.limits.max_force_n + 1e-9);
    const double rate = b.cycle().pacing().rate();
    EXPECT_LE(std::abs(rate - last_rate), c.pacing.caution_rate_change_per_s * dt + 1e-12);
    last_f = out.force_n;
    last_rate = rate;
    const bool now = out.record.risk_tier == static_cast<std::uint8_t>(control::Tier::kCaution);
    caution_cycles += now ? 1 : 0;
    entries += now && !was ? 1 : 0;
    was = now;
    return out;
  };
  for (int k = 0; k < 110; ++k)  // 3 cm/s behind: beyond 0.03 m of lag after 1 s
    cycle(0.27);
  EXPECT_EQ(b.cycle().risk().tier(), control::Tier::kCaution);
  EXPECT_EQ(b.cycle().output().record.risk_sources, control::kSourceDisplacement);
  for (int k = 0; k < 60; ++k)  // he keeps the lag: the pace falls to CAUTION's 0.6 (or less)
    cycle(0.3);
  EXPECT_LE(b.cycle().pacing().rate(), c.pacing.caution_pace_scale + 1e-12);
  EXPECT_EQ(b.cycle().output().decision.mode, Mode::kTrack);  // never a mode change
  for (int k = 0; k < 300; ++k)  // he catches up: CAUTION ends, the prescription resumes
    cycle(0.4);
  EXPECT_EQ(b.cycle().risk().tier(), control::Tier::kNone);
  EXPECT_EQ(b.cycle().pacing().rate(), 1.0);
  EXPECT_EQ(entries, 1);
  EXPECT_GE(caution_cycles, 50);
  EXPECT_EQ(b.cycle().risk().cautionEntries(), 1u);
}

TEST(ControlCycle, ANonFiniteImuInCautionEndsTheTierAndStops) {
  Bench b({"caution.lstm=false", "caution.lag_m=0.03", "trigger.speed_gap_mps=0.0"});
  b.step(OperatorCommand::kArm);
  b.step(OperatorCommand::kTrack);
  for (int k = 0; k < 120 && b.cycle().risk().tier() != control::Tier::kCaution; ++k)
    b.step(OperatorCommand::kNone, moving(0.27));
  ASSERT_EQ(b.cycle().risk().tier(), control::Tier::kCaution);
  const CycleOutput& out = b.step(OperatorCommand::kNone, [](CycleInput& in) {
    moving(0.27)(in);
    static msg::ImuSample bad;
    bad.t_ns = in.now_ns;
    bad.accel_mps2 = Vec3(std::numeric_limits<double>::quiet_NaN(), 0.0, 9.81);
    in.imu = std::span<const msg::ImuSample>(&bad, 1);
  });
  EXPECT_EQ(out.record.risk_tier, 0);
  EXPECT_EQ(out.decision.mode, Mode::kSafeStop);
  EXPECT_EQ(out.decision.latched, Cause::kNonFinite);
}

/// A bench in FALL_GUARD: the patient stopped behind the moving walker.
Bench inFallGuard() {
  Bench b;
  trackUntilItEnds(b, 0.0, 100);
  EXPECT_EQ(b.cycle().output().decision.mode, Mode::kFallGuard);
  return b;
}

TEST(ControlCycle, FallGuardNeverDrivesFasterThanThePatientWasAtEntry) {
  Bench b = inFallGuard();
  // He had stopped when the alarm came; if he (or a bad IR sensor) then says 0.3 m/s, the
  // reference stays at his speed at entry, 0: the session ends standing, the forces change
  // within the rate limit.
  Vec4 last = b.cycle().output().force_n;
  for (int k = 0; k < 300; ++k) {
    const CycleOutput& out = b.step(OperatorCommand::kNone, moving(0.3));
    EXPECT_LE(out.record.ref_velocity.head<2>().norm(), 1e-12);
    EXPECT_LE((out.force_n - last).cwiseAbs().maxCoeff(), 6.0 + 1e-9);
    last = out.force_n;
  }
}

TEST(ControlCycle, FallGuardsEnvelopeFallsAtTheGuardDeceleration) {
  Bench b;
  // The patient slows to 0.18 m/s: 1.2 mm of lag per cycle, FALL_GUARD after ~84 cycles.
  trackUntilItEnds(b, 0.18, 200);
  ASSERT_EQ(b.cycle().output().decision.mode, Mode::kFallGuard);
  // He walks on at 0.18 m/s: the reference follows him, then falls at 0.1 m/s² to zero.
  for (int k = 1; k <= 250; ++k) {
    const CycleOutput& out = b.step(OperatorCommand::kNone, moving(0.18));
    const double cap = std::max(0.0, 0.18 - 0.1 * 0.01 * k);
    EXPECT_NEAR(out.record.ref_velocity.x(), cap, 1e-9) << k;
  }
}

TEST(ControlCycle, AStaleOrNonFiniteInputInFallGuardIsASafeStopWithoutAJump) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  {
    Bench b = inFallGuard();
    std::int64_t frozen = -1;
    int cycles = 0;
    Vec4 last = b.cycle().output().force_n;
    while (b.cycle().output().decision.mode == Mode::kFallGuard && cycles < 100) {
      const CycleOutput& out = b.step(OperatorCommand::kNone, [&](CycleInput& in) {
        moving(0.0)(in);
        if (frozen < 0) frozen = in.speed.t_ns;
        in.speed.t_ns = frozen;  // the IR stops arriving
      });
      EXPECT_LE((out.force_n - last).cwiseAbs().maxCoeff(), 6.0 + 1e-9);
      last = out.force_n;
      ++cycles;
    }
    EXPECT_EQ(b.cycle().output().decision.latched, Cause::kSpeedTimeout);
    EXPECT_EQ(b.cycle().output().decision.phase, StopPhase::kBraking);
    EXPECT_EQ(cycles, 22);  // speed_timeout_s = 0.2 s: the 22nd cycle (0.21 s) is stale
  }
  {
    Bench b = inFallGuard();
    const Vec4 before = b.cycle().output().force_n;
    const CycleOutput& out = b.step(OperatorCommand::kNone, [&](CycleInput& in) {
      moving(0.0)(in);
      in.speed.velocity.x() = nan;
    });
    EXPECT_EQ(out.decision.mode, Mode::kSafeStop);
    EXPECT_EQ(out.decision.latched, Cause::kNonFinite);
    EXPECT_TRUE(out.force_n.allFinite());
    EXPECT_LE((out.force_n - before).cwiseAbs().maxCoeff(), 6.0 + 1e-9);
  }
}

TEST(ControlCycle, SamplesReadTogetherAreSpacedBackToTheSensorsRate) {
  // Four samples stamped with one receipt time reach the fall predictor 2.5 ms apart, so a
  // 50 Hz model step gets 8 of them: 200 samples in 0.5 s are 25 model steps, not 12.
  Bench b;
  for (int i = 0; i < 50; ++i)
    b.step();
  ASSERT_NE(b.cycle().fallPredictor(), nullptr);
  EXPECT_EQ(b.cycle().fallPredictor()->counters().samples, 200u);
  EXPECT_GE(b.cycle().fallPredictor()->counters().steps, 24u);
  EXPECT_EQ(b.cycle().fallPredictor()->counters().invalid_samples, 0u);
}

/// The MPC on the simulated walker, TRACK entered; then `fault` at 10 s.
struct StopRun {
  double max_decel = 0.0;      // along the walker's velocity, m/s², true
  double max_rate_step = 0.0;  // |Δf| per cycle, N
  Mode mode = Mode::kIdle;
  StopPhase phase = StopPhase::kNone;
  Cause latched = Cause::kNone;
  double speed_at_end = 0.0;
  // A failed solve in SAFE_STOP: how much any wheel's |f| grew (≤ 0: the forces ramp down).
  double growth_while_failing = 0.0;
  int failed_while_stopping = 0;
};

StopRun stopAfterTenSeconds(const std::function<OperatorCommand(app::SimSession&)>& fault,
                            int cycles = 400) {
  app::SimSession s(config(), kConfig, app::sessionOptionsFor("mpc"));
  s.run(10.0);
  EXPECT_EQ(s.output().decision.mode, Mode::kTrack);
  StopRun r;
  Vec3 v_last = s.walker().plant().state().velocity;
  Vec4 f_last = s.output().force_n;
  OperatorCommand c = fault(s);
  for (int k = 0; k < cycles; ++k) {
    s.step(c);
    c = OperatorCommand::kNone;
    if (s.output().decision.mode == Mode::kSafeStop && s.output().record.control_status == 2) {
      ++r.failed_while_stopping;
      r.growth_while_failing = std::max(
          r.growth_while_failing, (s.output().force_n.cwiseAbs() - f_last.cwiseAbs()).maxCoeff());
    }
    const Vec3 v = s.walker().plant().state().velocity;
    const double speed = v.head<2>().norm();
    if (speed > 1e-3) {
      const double decel = -(v - v_last).head<2>().dot(v.head<2>() / speed) / 0.01;
      r.max_decel = std::max(r.max_decel, decel);
    }
    r.max_rate_step =
        std::max(r.max_rate_step, (s.output().force_n - f_last).cwiseAbs().maxCoeff());
    v_last = v;
    f_last = s.output().force_n;
  }
  std::printf("max deceleration %.3f m/s2, max force step %.2f N\n", r.max_decel, r.max_rate_step);
  r.mode = s.output().decision.mode;
  r.phase = s.output().decision.phase;
  r.latched = s.output().decision.latched;
  r.speed_at_end = s.walker().plant().state().velocity.head<2>().norm();
  return r;
}

TEST(ControlCycle, AnOperatorStopBrakesWithinTheStopDecelerationThenReleases) {
  const StopRun r = stopAfterTenSeconds([](app::SimSession&) { return OperatorCommand::kStop; });
  EXPECT_EQ(r.mode, Mode::kIdle);
  EXPECT_EQ(r.phase, StopPhase::kReleased);
  EXPECT_LT(r.speed_at_end, 0.03);
  EXPECT_LE(r.max_decel, 0.5 * 1.2);       // stop.decel_mps2 = 0.5, plus the plant's own friction
  EXPECT_LE(r.max_rate_step, 6.0 + 1e-9);  // 600 N/s at 100 Hz
}

TEST(ControlCycle, LosingTheCameraStopsSafelyOnWheelOdometry) {
  const StopRun r = stopAfterTenSeconds([](app::SimSession& s) {
    sim::WireFaults f = s.hal().devices().faults();
    f.udp_loss_probability = 1.0;  // camera and IR both gone
    EXPECT_TRUE(s.hal().devices().setFaults(f));
    return OperatorCommand::kNone;
  });
  EXPECT_EQ(r.mode, Mode::kSafeStop);
  EXPECT_EQ(r.latched, Cause::kPoseTimeout);
  EXPECT_EQ(r.phase, StopPhase::kReleased);
  EXPECT_LT(r.speed_at_end, 0.03);
  EXPECT_LE(r.max_decel, 0.5 * 1.2);
  EXPECT_LE(r.max_rate_step, 6.0 + 1e-9);
}

TEST(ControlCycle, ACameraJumpThatPersistsStopsSafelyOnWheelOdometry) {
  for (const bool turn : {false, true}) {
    const StopRun r = stopAfterTenSeconds([&](app::SimSession& s) {
      sim::WireFaults f = s.hal().devices().faults();
      (turn ? f.udp_pose_turn_rad : f.udp_pose_offset_m) = turn ? std::numbers::pi / 2.0 : 0.5;
      EXPECT_TRUE(s.hal().devices().setFaults(f));
      return OperatorCommand::kNone;
    });
    EXPECT_EQ(r.mode, Mode::kSafeStop) << turn;
    EXPECT_EQ(r.latched, Cause::kPoseTimeout) << turn;
    EXPECT_EQ(r.phase, StopPhase::kReleased) << turn;
    EXPECT_LT(r.speed_at_end, 0.03) << turn;
    EXPECT_LE(r.max_decel, 0.5 * 1.2) << turn;
    EXPECT_LE(r.max_rate_step, 6.0 + 1e-9) << turn;
  }
}

TEST(ControlCycle, AFrozenDriveFeedbackStopsTheWalkerSafely) {
  const StopRun r = stopAfterTenSeconds(
      [](app::SimSession& s) {
        sim::WireFaults f = s.hal().devices().faults();
        f.can_freeze = true;
        EXPECT_TRUE(s.hal().devices().setFaults(f));
        return OperatorCommand::kNone;
      },
      1500);
  EXPECT_EQ(r.mode, Mode::kSafeStop);
  EXPECT_EQ(r.latched, Cause::kDriveDisagreement);
  EXPECT_EQ(r.phase, StopPhase::kReleased);
  EXPECT_LT(r.speed_at_end, 0.03);
  EXPECT_LE(r.max_rate_step, 6.0 + 1e-9);
}

TEST(ControlCycle, AFailingSolverStopsTheWalkerAndBrakingNeverHoldsTheForce) {
  const StopRun r = stopAfterTenSeconds([](app::SimSession& s) {
    s.cycle().mpc().failNextSolves(30);
    return OperatorCommand::kNone;
  });
  EXPECT_EQ(r.mode, Mode::kSafeStop);
  EXPECT_EQ(r.latched, Cause::kSolverFailures);
  EXPECT_EQ(r.phase, StopPhase::kReleased);
  EXPECT_EQ(r.failed_while_stopping, 27);  // 30 failures, the streak of 3 before SAFE_STOP
  EXPECT_LE(r.growth_while_failing, 1e-9);
  EXPECT_LT(r.speed_at_end, 0.03);
  EXPECT_LE(r.max_rate_step, 6.0 + 1e-9);
}

TEST(ControlCycle, OneHundredThousandCyclesOfTheRealLoopAllocateNothing) {
  // The daemon's loop — drain and decode the wires, the whole cycle, encode the command — on
  // the simulated HAL, through every mode: TRACK, a fall (FALL_GUARD and the end of the
  // session), a stop, ACTIVE and its end, SAFE_STOP and its reset.
  app::WalkerConfig c =
      config({"sim.incoordination.enabled=true", "sim.incoordination.earliest_s=30.0",
              "sim.incoordination.latest_s=31.0"});
  c.sim.seed = 2;
  app::SimSessionOptions o = app::sessionOptionsFor("mpc");
  app::SimSession s(c, kConfig, o);
  s.run(1.0);  // warm-up: the first cycles of every stage
  hal::SimHal& hal = s.hal();
  app::ControlLoop& loop = s.loop();
  std::uint64_t allocations = 0;
  std::array<std::uint64_t, control::kModeCount> cycles_in{};
  OperatorCommand next = OperatorCommand::kNone;
  for (int k = 0; k < 100000; ++k) {
    // The operator's script: every 60 s arm and start again, alternating TRACK and ACTIVE.
    const int phase = k % 6000;
    next = phase == 100   ? OperatorCommand::kResetFault
           : phase == 110 ? OperatorCommand::kArm
           : phase == 120
               ? ((k / 6000) % 2 == 0 ? OperatorCommand::kTrack : OperatorCommand::kActive)
           : phase == 5000 ? OperatorCommand::kStop
                           : OperatorCommand::kNone;
    // 1.8 s into a session (a fatigued patient's TRACK session may end in FALL_GUARD soon after).
    if (phase == 300 && (k / 6000) % 3 == 2)
      hal.clock().sleepUntil(hal.clock().nowNs() + 300'000'000);
    test::AllocationCounter count;
    const CycleOutput& out = loop.runCycle(next);
    allocations += count.count();
    ++cycles_in[static_cast<std::size_t>(out.decision.mode)];
  }
  EXPECT_EQ(allocations, 0u);
  for (std::size_t m = 0; m < control::kModeCount; ++m)
    EXPECT_GT(cycles_in[m], 0u) << control::toString(static_cast<Mode>(m));
}

TEST(ControlCycle, TheRealLoopMakesNoSystemCallAndTakesNoLock) {
  // The same loop under a seccomp trap: a cycle that made any system call — a sleep, a futex
  // wait on a contended lock, a log line written, a file or socket touched — or took a pthread
  // lock would be counted. (On the simulated HAL: the devices' own non-blocking reads and writes
  // are the hal/ tests' subject; here the cycle and the loop around it.)
  app::WalkerConfig c =
      config({"sim.incoordination.enabled=true", "sim.incoordination.earliest_s=30.0",
              "sim.incoordination.latest_s=31.0"});
  c.sim.seed = 2;
  app::SimSession s(c, kConfig, app::sessionOptionsFor("mpc"));
  s.run(1.0);
  hal::SimHal& hal = s.hal();
  app::ControlLoop& loop = s.loop();
  std::string trap_error;
  test::RtProbeCounts probe_check, cycles;
  std::array<std::uint64_t, control::kModeCount> cycles_in{};
  std::thread measured([&] {
    trap_error = test::trapSystemCalls();
    if (!trap_error.empty()) return;
    // The probe itself can fail a test: one write and one lock are seen.
    std::mutex m;
    test::beginRtProbe();
    const ssize_t written = write(STDERR_FILENO, "", 0);
    m.lock();
    m.unlock();
    probe_check = test::endRtProbe();
    EXPECT_EQ(written, -1);  // ENOSYS: the trapped call did not run
    test::beginRtProbe();
    for (int k = 0; k < 20000; ++k) {
      const int phase = k % 6000;
      const OperatorCommand next = phase == 100    ? OperatorCommand::kResetFault
                                   : phase == 110  ? OperatorCommand::kArm
                                   : phase == 120  ? ((k / 6000) % 2 == 0 ? OperatorCommand::kTrack
                                                                          : OperatorCommand::kActive)
                                   : phase == 5000 ? OperatorCommand::kStop
                                                   : OperatorCommand::kNone;
      if (k == 12300) hal.clock().sleepUntil(hal.clock().nowNs() + 300'000'000);  // → SAFE_STOP
      ++cycles_in[static_cast<std::size_t>(loop.runCycle(next).decision.mode)];
    }
    cycles = test::endRtProbe();
  });
  measured.join();
  if (!trap_error.empty()) GTEST_SKIP() << trap_error;
  EXPECT_EQ(probe_check.syscalls, 1u);
  if (test::locksCounted()) {
    EXPECT_EQ(probe_check.locks, 1u);
  }
  EXPECT_EQ(cycles.syscalls, 0u) << "first system call numbers: " << cycles.first[0] << " "
                                 << cycles.first[1] << " " << cycles.first[2];
  EXPECT_EQ(cycles.locks, 0u);
  for (std::size_t m = 0; m < control::kModeCount; ++m)
    EXPECT_GT(cycles_in[m], 0u) << control::toString(static_cast<Mode>(m));
}

}  // namespace
}  // namespace walker::cycle
