// The MPC in closed loop around the simulated walker (issue 3 acceptance), its reference
// interface for FALL_GUARD, its fallbacks, and its real-time contract.
#include "walker/control/mpc_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <vector>

#include "alloc_counter.hpp"
#include "controller_harness.hpp"
#include "walker/path/path.hpp"

namespace walker::control {
namespace {

const model::RobotModel kModel{model::RobotParams{}};
const path::EllipsePath kEllipse(20.0, 10.0, 4.0, 0.7853981633974483);

/// Runs the MPC inside the closed loop and records, per cycle, what the acceptance needs:
/// the true velocity of the plant, the slack and the planned velocity, QP statuses, and the
/// heap allocations made inside update().
class Probe final : public WheelController {
 public:
  Probe(MpcController& mpc, const sim::SimulatedWalker& walker) : mpc_(mpc), walker_(walker) {}
  ControllerOutput update(const ControllerInput& in) noexcept override {
    // The velocity the plant has now, i.e. what the previous cycle's command produced.
    const Vec3 v = walker_.plant().state().velocity;
    if (in.t_s >= 5.0)
      for (int c = 0; c < 3; ++c)
        max_excess = std::max(max_excess, std::abs(v[c]) / mpc_.params().max_velocity[c] - 1.0);
    ControllerOutput out;
    {
      test::AllocationCounter counter;
      out = mpc_.update(in);
      allocations += counter.count();
    }
    const MpcDiagnostics& d = mpc_.diagnostics();
    ++cycles;
    if (d.qp.status != qp::QpStatus::kOptimal) ++failures;
    max_slack = std::max(max_slack, d.slack);
    max_iterations = std::max(max_iterations, d.qp.iterations);
    for (int c = 0; c < 3; ++c)
      max_planned_excess =
          std::max(max_planned_excess,
                   std::abs(d.predicted_velocity[c]) - mpc_.params().max_velocity[c] - d.slack);
    return out;
  }
  void reset(const Vec4& f) noexcept override { mpc_.reset(f); }
  const char* name() const noexcept override { return "probe"; }

  long cycles = 0, failures = 0;
  std::uint64_t allocations = 0;
  double max_excess = -1.0, max_slack = 0.0, max_planned_excess = -1.0;
  int max_iterations = 0;

 private:
  MpcController& mpc_;
  const sim::SimulatedWalker& walker_;
};

/// One closed loop: the MPC (with the probe around it) driving a simulated walker.
struct MpcRun {
  MpcRun(const sim::SimParams& p, const MpcParams& mp, const path::Path& path)
      : mpc(kModel, mp, ForceLimits{}), walker(p), probe(mpc, walker), path_(path) {
    mpc.setPath(&path);
  }
  sim::RunSummary run(double seconds) {
    return test::runController(walker, probe, path_, 100.0, seconds);
  }
  MpcController mpc;
  sim::SimulatedWalker walker;
  Probe probe;

 private:
  const path::Path& path_;
};

sim::SimParams mismatch(double mass_scale) {
  sim::SimParams p;
  p.plant.body.robot_mass_kg *= mass_scale;
  p.plant.body.patient_mass_kg *= mass_scale;
  p.plant.body.cog_offset_m *= 2.0;
  return p;
}

TEST(MpcController, FollowsTheEllipseDespiteMassAndCogMismatchFor10000Cycles) {
  for (const double mass_scale : {1.2, 0.8}) {
    auto run = std::make_unique<MpcRun>(mismatch(mass_scale), MpcParams{}, kEllipse);
    const sim::RunSummary s = run->run(100.0);
    const Probe* probe = &run->probe;
    ASSERT_TRUE(s.completed) << s.error;
    EXPECT_EQ(s.cycles, 10000);
    std::printf(
        "mass x%.1f, r0 x2: RMS velocity error %.4f %.4f %.4f, RMS position error %.4f m, "
        "max |f| %.2f N, max |df/dt| %.1f N/s, solver failures %ld, max iterations %d, max "
        "speed excess %.3f\n",
        mass_scale, s.rms_velocity_error.x(), s.rms_velocity_error.y(), s.rms_velocity_error.z(),
        s.rms_position_error_m, s.max_force_n, s.max_force_rate_nps, probe->failures,
        probe->max_iterations, probe->max_excess);
    for (int c = 0; c < 3; ++c)
      EXPECT_LE(s.rms_velocity_error[c], 0.02) << "axis " << c;
    EXPECT_LE(s.rms_position_error_m, 0.05);
    EXPECT_LE(s.max_force_n, 60.0 + 1e-9);
    EXPECT_LE(s.max_force_rate_nps, 600.0 + 1e-6);
    EXPECT_EQ(s.invalid_outputs, 0);
    EXPECT_EQ(probe->failures, 0);
    EXPECT_LT(probe->max_excess, 0.05);
    EXPECT_LE(probe->max_planned_excess, 1e-6);
    EXPECT_EQ(probe->allocations, 0u);
  }
}

TEST(MpcController, HoldsTheSpeedLimitWhenThePathAsksForMore) {
  // The paper's pace asks up to 2 m/s along x; with v_max = 1 m/s the MPC must cap the walker
  // near 1 m/s, exceeding it only through the slack and by less than 5 %.
  const path::EllipsePath fast(20.0, 10.0, 1.0, 0.7853981633974483);
  sim::SimParams p = mismatch(1.2);
  p.initial.velocity = Vec3(0.0, 1.0, 0.0);
  p.patient.max_speed_mps = 2.5;
  auto run = std::make_unique<MpcRun>(p, MpcParams{}, fast);
  const sim::RunSummary s = run->run(60.0);
  const Probe* probe = &run->probe;
  ASSERT_TRUE(s.completed) << s.error;
  std::printf("path at 2 m/s, v_max 1 m/s: max speed excess %.4f, max slack %.4f, failures %ld\n",
              probe->max_excess, probe->max_slack, probe->failures);
  EXPECT_GT(s.rms_position_error_m, 1.0);  // it really could not follow
  EXPECT_LT(probe->max_excess, 0.05);
  EXPECT_GT(probe->max_excess, -0.05);  // and it did drive at the limit
  EXPECT_LE(probe->max_planned_excess, 1e-6);
  EXPECT_EQ(probe->failures, 0);
  EXPECT_LE(s.max_force_n, 60.0 + 1e-9);
  EXPECT_LE(s.max_force_rate_nps, 600.0 + 1e-6);
}

ControllerInput standing(double t) {
  ControllerInput in;
  in.t_s = t;
  in.pose = Vec3(0.0, 0.0, 0.7853981633974483);
  in.desired.pose = in.pose;
  return in;
}

TEST(MpcController, TracksAVelocityHorizonGivenInItsInput) {
  MpcController mpc(kModel, {}, {});
  std::vector<Vec3> horizon(mpc.referenceLength(), Vec3(0.3, -0.1, 0.0));
  // The plant here is the model itself, integrated by Euler at the loop period.
  ControllerInput in = standing(0.0);
  in.velocity_horizon = horizon;
  ControllerOutput out;
  for (int k = 0; k < 500; ++k) {
    out = mpc.update(in);
    ASSERT_EQ(out.status, ControlStatus::kOk) << k;
    in.velocity += in.dt_s * kModel.acceleration(in.velocity, out.force_n, in.pose.z());
    in.pose += in.dt_s * in.velocity;
    in.t_s += in.dt_s;
  }
  EXPECT_NEAR(in.velocity.x(), 0.3, 1e-3);
  EXPECT_NEAR(in.velocity.y(), -0.1, 1e-3);
  EXPECT_NEAR(in.velocity.z(), 0.0, 1e-3);
}

TEST(MpcController, RefusesAHorizonOfTheWrongLengthOrWithANaN) {
  MpcController mpc(kModel, {}, {});
  std::vector<Vec3> horizon(mpc.referenceLength(), Vec3(0.3, 0.0, 0.0));
  ControllerInput in = standing(0.0);
  in.velocity_horizon = std::span<const Vec3>(horizon.data(), horizon.size() - 1);
  EXPECT_EQ(mpc.update(in).status, ControlStatus::kInvalidInput);
  horizon[3].y() = std::numeric_limits<double>::quiet_NaN();
  in.velocity_horizon = horizon;
  EXPECT_EQ(mpc.update(in).status, ControlStatus::kInvalidInput);
  horizon[3].y() = 0.0;
  EXPECT_EQ(mpc.update(in).status, ControlStatus::kOk);
  // Without a horizon the same controller is back on its path (here: `desired`).
  EXPECT_EQ(mpc.update(standing(0.01)).status, ControlStatus::kOk);
}

TEST(MpcController, SolverFailureHoldsTheLastInputAndFlagsTheCycle) {
  MpcParams p;
  p.max_iterations = 1;  // a 1 m/s velocity error needs tens of working-set changes
  MpcController mpc(kModel, p, {});
  mpc.setPath(&kEllipse);
  const Vec4 applied(3.0, -2.0, 1.0, 0.5);
  mpc.reset(applied);
  ControllerInput in;
  in.desired = kEllipse.at(0.0);
  in.pose = in.desired.pose;
  in.velocity = in.desired.velocity + Vec3(1.0, 0.0, 0.0);
  const ControllerOutput out = mpc.update(in);
  EXPECT_EQ(out.status, ControlStatus::kSolverFailed);
  EXPECT_EQ(out.force_n, applied);
  EXPECT_EQ(mpc.diagnostics().qp.status, qp::QpStatus::kMaxIterations);
}

TEST(MpcController, AnInjectedFailureIsHandledAsARealOneForExactlyItsSolves) {
  MpcController mpc(kModel, {}, {});
  mpc.setPath(&kEllipse);
  const Vec4 applied(3.0, -2.0, 1.0, 0.5);
  mpc.reset(applied);
  ControllerInput in;
  in.desired = kEllipse.at(0.0);
  in.pose = in.desired.pose;
  in.velocity = in.desired.velocity;
  mpc.failNextSolves(2);
  for (int k = 0; k < 2; ++k) {
    const ControllerOutput out = mpc.update(in);
    EXPECT_EQ(out.status, ControlStatus::kSolverFailed) << k;
    EXPECT_EQ(out.force_n, applied) << k;  // u(k-1) held, as for a real failure
    EXPECT_EQ(mpc.diagnostics().qp.status, qp::QpStatus::kMaxIterations);
  }
  EXPECT_EQ(mpc.update(in).status, ControlStatus::kOk);  // the third solve is the solver's own
  EXPECT_EQ(mpc.injectedFailures(), 2u);
  mpc.failNextSolves(5);
  mpc.failNextSolves(1);  // replaces what was pending
  EXPECT_EQ(mpc.update(in).status, ControlStatus::kSolverFailed);
  EXPECT_EQ(mpc.update(in).status, ControlStatus::kOk);
  EXPECT_EQ(mpc.injectedFailures(), 3u);
}

TEST(MpcController, NonFiniteInputRampsTheForcesTowardsZero) {
  MpcController mpc(kModel, {}, {});
  mpc.reset(Vec4::Constant(30.0));
  ControllerInput in = standing(0.0);
  in.velocity.x() = std::numeric_limits<double>::quiet_NaN();
  const ControllerOutput out = mpc.update(in);
  EXPECT_EQ(out.status, ControlStatus::kInvalidInput);
  EXPECT_EQ(out.force_n, Vec4::Constant(24.0));  // 600 N/s × 10 ms down from 30 N
}

TEST(MpcController, UnusableParametersAreRefusedNamingTheField) {
  auto error = [](MpcParams p) {
    try {
      MpcController mpc(kModel, p, {});
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  MpcParams p;
  p.control_horizon = 31;
  EXPECT_NE(error(p).find("mpc.control_horizon"), std::string::npos);
  p = {};
  p.prediction_horizon = 61;
  EXPECT_NE(error(p).find("mpc.prediction_horizon"), std::string::npos);
  p = {};
  p.velocity_weight.y() = 0.0;
  EXPECT_NE(error(p).find("mpc.velocity_weight"), std::string::npos);
  p = {};
  p.max_velocity.z() = std::numeric_limits<double>::infinity();
  EXPECT_NE(error(p).find("mpc.max_velocity"), std::string::npos);
  EXPECT_EQ(error({}), "accepted");
}

TEST(MpcController, TheQpHasThePapersSize) {
  MpcController mpc(kModel, {}, {});
  EXPECT_EQ(mpc.variables(), 41);     // 4·N_c + 1
  EXPECT_EQ(mpc.constraints(), 220);  // 4·N_c + 6·N_p
}

}  // namespace
}  // namespace walker::control
