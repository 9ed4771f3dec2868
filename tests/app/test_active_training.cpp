// Active training on the simulated walker (issue 7 acceptance): paper 001's case over
// repetitions, the decision against the patient, the wheel limits, and learning that survives a
// restart of the process.
#include "walker/app/active_training.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "walker/app/ilc_store.hpp"
#include "walker/app/scenario.hpp"

namespace walker::app {
namespace {

namespace fs = std::filesystem;
const std::string kShipped = std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml";

WalkerConfig activeConfig(std::vector<std::string> extra = {}) {
  std::vector<std::string> o = findScenario("active").overrides;
  o.insert(o.end(), extra.begin(), extra.end());
  return loadConfig(kShipped, o);
}

std::string tempFile(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("walker_active_" + name);
  fs::remove(p);
  fs::remove(p.string() + ".refused");
  return p.string();
}

ActiveSession run(const WalkerConfig& c, int iterations, const std::string& file = "",
                  std::string* notice = nullptr, const std::string& controller = "ilc") {
  ActiveOptions o;
  o.config_path = kShipped;
  o.iterations = iterations;
  o.learning_file = file;
  o.controller = controller;
  if (notice != nullptr) o.notice = [notice](const std::string& m) { *notice = m; };
  return runActiveTraining(c, o);
}

TEST(ActiveTraining, PapersCaseStaysInStepAndWithinTheWheelLimits) {
  const WalkerConfig c = activeConfig();
  const ActiveSession s = run(c, 10);
  ASSERT_EQ(s.iterations.size(), 10u);
  for (const ActiveIteration& it : s.iterations) {
    ASSERT_TRUE(it.completed) << it.error;
    EXPECT_TRUE(it.learned);
    std::string key = "k";  // (appended step by step: GCC 12's -Wrestrict misfires on a + b + c)
    key += std::to_string(it.k);
    key += "_rms_position_error_m";
    RecordProperty(key, std::to_string(it.rms_position_error_m));
    // decided velocity within τ_v of the patient's velocity after the first 2 s
    EXPECT_GE(it.in_step_fraction, 0.9) << it.k;       // the walking velocity the walker sees
    EXPECT_GE(it.in_step_true_fraction, 0.9) << it.k;  // the simulator's ground truth
    EXPECT_LE(it.max_force_n, c.limits.max_force_n) << it.k;  // never beyond the wheels
    // after the approach: centimetre tracking, no repetition worse than the first by much
    EXPECT_LT(it.rms_position_error_m, 0.012) << it.k;
    EXPECT_LT(it.rms_velocity_error_mps, 0.012) << it.k;
    // What is left after the approach is the offset at which z = 0 holds a walker whose
    // decided velocity departs from ẋ_d (eq. 8–9): predicted from V alone, within 2.5 mm
    // (measured: within 1.1 mm from k = 2 on; 2.3 mm at k = 1, where the decision still
    // explores faster than the walker's position can follow it).
    EXPECT_NEAR(it.rms_position_error_m, it.rms_held_position_error_m, 0.0025) << it.k;
  }
  EXPECT_GT(s.true_cog_offset_m,
            0.02 - 1e-12);  // the offset was drawn, and is unknown to the model
  EXPECT_LT(s.true_cog_offset_m, 0.08 + 1e-12);
}

TEST(ActiveTraining, LearningRemovesAnUnmodelledLoadAfterTheFirstRepetition) {
  // Starting on the path, with a patient 30 % heavier and wheels rubbing 7.5× harder than the
  // model knows: the feedback alone leaves centimetres, the learning takes most of it away.
  const std::vector<std::string> heavy = {"sim.initial_pose=[2.0, 2.0, 0.7853981633974483]",
                                          "sim.plant.mass_scale=1.3",
                                          "sim.plant.friction_ns_per_m=15.0"};
  const ActiveSession learning = run(activeConfig(heavy), 5);
  std::vector<std::string> off = heavy;
  off.push_back("active.ilc.learning_gain=0.0");
  const ActiveSession feedback = run(activeConfig(off), 5);
  for (int i = 1; i < 5; ++i) {
    EXPECT_LT(learning.iterations[i].rms_position_error_m,
              0.5 * learning.iterations[0].rms_position_error_m)
        << i;
    EXPECT_LT(learning.iterations[i].rms_position_error_m,
              0.15 * feedback.iterations[i].rms_position_error_m)
        << i;
  }
}

/// RMS position errors after the approach, k = 1, 2, …
std::vector<double> rmsByRepetition(const ActiveSession& s) {
  std::vector<double> r;
  for (const ActiveIteration& it : s.iterations) {
    EXPECT_TRUE(it.completed) << it.error;
    r.push_back(it.rms_position_error_m);
  }
  return r;
}

TEST(ActiveTraining, AgainstThePathsVelocityTheLearningConvergesAsTheoremOneSays) {
  // With e₂ against ẋ_d, eq. 9 is exact and nothing but sensor noise and gait is left that
  // differs between repetitions: from X(0), wheels rubbing 15× harder than the model knows,
  // the error after the approach falls to a few % of the first (issue 7's two criteria).
  const ActiveSession s = run(
      activeConfig({"active.ilc.track_decided_velocity=false", "sim.plant.friction_ns_per_m=30.0"}),
      10);
  const std::vector<double> rms = rmsByRepetition(s);
  RecordProperty("rms_by_repetition_m", ::testing::PrintToString(rms));
  ASSERT_EQ(rms.size(), 10u);
  EXPECT_GT(rms[0], 0.02);          // something repeatable to learn …
  EXPECT_LT(rms[4], 0.1 * rms[0]);  // … gone by k = 5
  for (std::size_t k = 3; k < rms.size(); ++k)
    EXPECT_LE(rms[k], rms[k - 1]) << "k = " << k + 1;  // non-increasing from k = 3
  for (const ActiveIteration& it : s.iterations) {
    EXPECT_EQ(it.rms_held_position_error_m, 0.0);
    EXPECT_LE(it.max_force_n, 60.0);
  }
  // The paper's case itself: less to learn, the same monotone fall.
  const std::vector<double> paper =
      rmsByRepetition(run(activeConfig({"active.ilc.track_decided_velocity=false"}), 10));
  for (std::size_t k = 1; k < paper.size(); ++k)
    EXPECT_LE(paper[k], paper[k - 1]) << "k = " << k + 1;
  EXPECT_LT(paper.back(), 0.5 * paper.front());
}

TEST(ActiveTraining, ARestartFromTheLearningFileContinuesExactlyWhereItStopped) {
  const WalkerConfig c = activeConfig();
  const std::string once = tempFile("once.ilc");
  const std::string twice = tempFile("twice.ilc");
  const ActiveSession straight = run(c, 4, once);
  run(c, 2, twice);  // the process "dies" here: all it leaves is the file
  std::string notice;
  const ActiveSession resumed = run(c, 2, twice, &notice);
  EXPECT_NE(notice.find("resuming after 2 learned repetitions"), std::string::npos) << notice;
  ASSERT_EQ(resumed.iterations.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(resumed.iterations[i].k, straight.iterations[i + 2].k);
    EXPECT_EQ(resumed.iterations[i].rms_position_error_m,
              straight.iterations[i + 2].rms_position_error_m);
    EXPECT_EQ(resumed.iterations[i].max_force_n, straight.iterations[i + 2].max_force_n);
  }
  fs::remove(once);
  fs::remove(twice);
}

TEST(ActiveTraining, ALearningFileFromAnotherRepetitionLengthIsRefusedAndKept) {
  const std::string file = tempFile("other_length.ilc");
  run(activeConfig({"active.repetition_s=10.0"}), 1, file);
  std::string notice;
  const ActiveSession s = run(activeConfig(), 1, file, &notice);
  EXPECT_NE(notice.find("refused"), std::string::npos) << notice;
  EXPECT_NE(notice.find("1000 samples, this one has 2000"), std::string::npos) << notice;
  EXPECT_EQ(s.iterations.front().k, 1);  // learning restarted from zero
  EXPECT_TRUE(fs::exists(file + ".refused"));
  EXPECT_TRUE(fs::exists(file));  // … and the new learning was saved in its place
  fs::remove(file);
  fs::remove(file + ".refused");
}

TEST(ActiveTraining, ComparesWithAnyRegisteredController) {
  const ActiveSession s = run(activeConfig(), 2, "", nullptr, "tracking");
  ASSERT_EQ(s.iterations.size(), 2u);
  EXPECT_TRUE(std::isnan(s.iterations[0].in_step_fraction));  // it has no decision
  EXPECT_LE(s.iterations[0].max_force_n, 60.0);
  EXPECT_THROW(run(activeConfig(), 1, "", nullptr, "pid"), ConfigError);
}

TEST(ActiveConfig, TheShippedFileTracksTheDecidedVelocityOfEquation8) {
  EXPECT_TRUE(loadConfig(kShipped).active.ilc.track_decided_velocity);
}

TEST(ActiveConfig, RepetitionLongerThanTheMemoryIsRefusedNamingTheKey) {
  try {
    activeConfig({"active.repetition_s=200.0"});
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("active.repetition_s"), std::string::npos) << e.what();
  }
  try {
    activeConfig({"active.ilc.delta_z=0.0"});
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("active.ilc.delta_z"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace walker::app
