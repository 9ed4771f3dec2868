// The daemon's cycle on the in-process simulated walker (app::SimSession): the issue-2 and
// issue-3 closed-loop figures through the wire protocols, the patient who falls under a
// controller that ignores him, and bit-for-bit reproducibility.
#include "walker/app/sim_session.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "walker/app/scenario.hpp"

namespace walker::app {
namespace {

const std::string kConfig = std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml";

WalkerConfig config(const std::vector<std::string>& overrides = {}) {
  return loadConfig(kConfig, overrides);
}

sim::RunSummary run(const WalkerConfig& c, const std::string& controller, double seconds,
                    const std::string& telemetry = "") {
  SimSessionOptions o = sessionOptionsFor(controller);
  o.telemetry_file = telemetry;
  SimSession s(c, kConfig, o);
  s.run(seconds);
  s.finish();
  EXPECT_EQ(s.startError(), "");
  return s.summary();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(SimSession, TheTrackingControllerFollowsTheEllipseWithoutIncoordination) {
  const sim::RunSummary s = run(config(), "tracking", 60.0);
  ASSERT_TRUE(s.completed) << s.error;
  RecordProperty("rms_position_error_m", std::to_string(s.rms_position_error_m));
  EXPECT_LT(s.rms_position_error_m, 0.01);
  EXPECT_LT(s.rms_velocity_error.head<2>().maxCoeff(), 0.01);
  EXPECT_FALSE(s.fall.fell);
  EXPECT_LE(s.max_force_n, 60.0);
  EXPECT_LE(s.max_force_rate_nps, 600.0 + 1e-6);
  EXPECT_EQ(s.invalid_outputs, 0);
  EXPECT_GT(s.tracking_cycles, 5400);
}

TEST(SimSession, TheMpcFollowsTheEllipseDespitePlantMismatch) {
  const sim::RunSummary s =
      run(config({"sim.plant.mass_scale=1.2", "sim.plant.cog_offset_scale=2.0"}), "mpc", 60.0);
  ASSERT_TRUE(s.completed) << s.error;
  RecordProperty("rms_position_error_m", std::to_string(s.rms_position_error_m));
  EXPECT_LT(s.rms_position_error_m, 0.01);
  EXPECT_LE(s.max_force_rate_nps, 600.0 + 1e-6);
  EXPECT_EQ(s.invalid_outputs, 0);
}

TEST(SimSession, ThePatientWhoseLegsGiveOutFallsUnderTheTrackingController) {
  // The tracking-only controller ignores the patient (paper 000 §3.3: the baseline, without
  // the pacing and FALL_GUARD of issue 12): whenever the legs give out for good (fatigue) the
  // patient falls; a stumble may be recovered.
  int fell = 0, fatigue = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    WalkerConfig c = config(
        {"sim.incoordination.enabled=true", "pacing.enabled=false", "supervisor.fall_guard=false"});
    c.sim.seed = seed;
    const sim::RunSummary s = run(c, "tracking", 60.0);
    ASSERT_TRUE(s.completed) << s.error;
    if (s.event.kind == sim::IncoordinationKind::kFatigue) {
      ++fatigue;
      EXPECT_TRUE(s.fall.fell) << "seed " << seed;
    }
    if (s.fall.fell) {
      ++fell;
      EXPECT_GT(s.fall.onset_s, s.event.onset_s);
    }
  }
  RecordProperty("falls_of_10", std::to_string(fell));
  EXPECT_GE(fell, 5);
  EXPECT_EQ(fell, fatigue);
}

TEST(SimSession, TheSameSeedGivesIdenticalTelemetryAnotherSeedDoesNot) {
  WalkerConfig c = config({"sim.incoordination.enabled=true", "sim.randomize_cog=true"});
  c.sim.seed = 77;
  const std::string dir = ::testing::TempDir();
  run(c, "mpc", 20.0, dir + "/seed77a.csv");
  run(c, "mpc", 20.0, dir + "/seed77b.csv");
  c.sim.seed = 78;
  run(c, "mpc", 20.0, dir + "/seed78.csv");
  const std::string a = slurp(dir + "/seed77a.csv");
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 2001);  // header + 2000 cycles
  EXPECT_EQ(a, slurp(dir + "/seed77b.csv"));
  EXPECT_EQ(slurp(dir + "/seed77a.truth.csv"), slurp(dir + "/seed77b.truth.csv"));
  EXPECT_NE(a, slurp(dir + "/seed78.csv"));
}

/// The first 5 s of TRACK from the default start (the walker at the path's start, heading 0, the
/// path's heading 45°): the largest true yaw rate, yaw acceleration and wheel force.
struct Arming {
  double max_rate = 0.0, max_accel = 0.0, max_force = 0.0;
};

Arming armFrom(const WalkerConfig& c) {
  SimSessionOptions o = sessionOptionsFor("mpc");
  Arming a;
  double last_rate = 0.0;
  o.on_cycle = [&](const cycle::CycleOutput& out, const sim::TruthRecord& truth) {
    if (truth.t_s > 5.0) return;
    a.max_rate = std::max(a.max_rate, std::abs(truth.velocity.z()));
    a.max_accel = std::max(a.max_accel, std::abs(truth.velocity.z() - last_rate) / 0.01);
    last_rate = truth.velocity.z();
    a.max_force = std::max(a.max_force, out.force_n.cwiseAbs().maxCoeff());
  };
  SimSession s(c, kConfig, o);
  s.run(5.0);
  return a;
}

TEST(SimSession, ArmingJoinsThePathWithinTheJoinLimitsInsteadOfAStep) {
  const WalkerConfig c = config();
  const Arming join = armFrom(c);
  const Arming step = armFrom(config({"join.enabled=false"}));
  RecordProperty("join_max_yaw_rate", std::to_string(join.max_rate));
  RecordProperty("step_max_yaw_rate", std::to_string(step.max_rate));
  std::printf(
      "arming: join max yaw rate %.3f rad/s, yaw accel %.2f rad/s2, force %.1f N; "
      "step start %.3f rad/s, %.2f rad/s2, %.1f N\n",
      join.max_rate, join.max_accel, join.max_force, step.max_rate, step.max_accel, step.max_force);
  // The reference turns within 0.5 rad/s and 0.5 rad/s²; the walker follows it closely.
  EXPECT_LE(join.max_rate, c.join.max_rate_rps * 1.1);
  EXPECT_LE(join.max_accel, c.join.max_angular_accel_rps2 * 1.5);
  EXPECT_LT(join.max_force, 0.5 * c.limits.max_force_n);
  // The paper's step start: full force and a spin beyond the join's limit.
  EXPECT_GT(step.max_rate, c.join.max_rate_rps * 1.2);
  EXPECT_GE(step.max_force, c.limits.max_force_n - 1e-6);
}

TEST(SimSession, TruthPathsSitBesideTheTelemetry) {
  EXPECT_EQ(truthPathFor("run.csv"), "run.truth.csv");
  EXPECT_EQ(truthPathFor("/tmp/a.b/run.wtl"), "/tmp/a.b/run.truth.csv");
  EXPECT_EQ(truthPathFor("/tmp/a.b/run"), "/tmp/a.b/run.truth.csv");
}

}  // namespace
}  // namespace walker::app
