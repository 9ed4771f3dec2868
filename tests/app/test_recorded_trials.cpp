// Recorded patients: SisFall trials as the simulated chest IMU — the axis conversion through
// the daemon's mounting, walking + event concatenation, the onset rule, skipped trials, and
// which subjects may be played.
#include "walker/app/recorded_trials.hpp"

#include <gtest/gtest.h>

#include "temp_folder.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "walker/app/fall_config.hpp"
#include "walker/app/fall_evaluation.hpp"
#include "walker/app/fall_model_file.hpp"
#include "walker/predict/imu_mounting.hpp"

namespace walker::app {
namespace {

namespace fs = std::filesystem;

struct TempDir : test::TempFolder {
  TempDir() : TempFolder("walker-recorded") {}
};

std::string row(int ax, int ay, int az, int gx = 0, int gy = 0, int gz = 0) {
  std::ostringstream s;
  s << ax << "," << ay << "," << az << "," << gx << "," << gy << "," << gz << ",0,0,0;\r\n";
  return s.str();
}

/// 2 s of walking: ±0.12 g vertical bounce at 2 Hz on SisFall's y (down), some yaw rate.
std::string walkingText() {
  std::string t;
  for (int i = 0; i < 400; ++i) {
    const double ph = 2.0 * std::numbers::pi * 2.0 * i / 200.0;
    t += row(static_cast<int>(std::lround(10 * std::sin(ph))),
             -256 + static_cast<int>(std::lround(30 * std::sin(ph))), 20, 0, 50, 0);
  }
  return t;
}

// A synthetic forward fall: standing at 1 g (256 counts on −y) for 1.5 s, free fall at 0.3 g
// until the impact at 2.2 s (sample 440, 8 g), then lying face down (−1 g on z).
constexpr int kImpact = 440;
std::string fallText() {
  std::string t;
  for (int i = 0; i < 600; ++i) {
    if (i < 300)
      t += row(0, -256, 0);
    else if (i < kImpact)
      t += row(0, -77, 0, 0, 0, 400);
    else if (i == kImpact)
      t += row(300, -2000, -900);
    else
      t += row(0, 0, -256);
  }
  return t;
}

/// The onset rule on the fall above (|ω| stays below 0.75 rad/s): the last 0.1 s with the
/// centred 0.1 s mean of |acc| within 1 ± 0.25 g ends at sample 296 (14 standing + 7 falling
/// samples average 0.767 g; one later, 0.734 g), so the loss of balance is sample 297 — 0.715 s
/// before the impact.
constexpr int kOnset = 297;

SisFallTrial parsed(const std::string& text) {
  SisFallTrial t;
  parseSisFallText(text, "test", t, {});
  return t;
}

struct Loaded {
  std::vector<RecordedCase> cases;
  std::vector<std::string> notes;
  int skipped = 0;
};

Loaded load(const TempDir& d, double walk_s, const RecordedPlayback& playback = {},
            const std::vector<std::string>& trials = {}) {
  Loaded l;
  l.cases = loadRecordedCases(
      d.path().string(), {"SA04"}, trials, walk_s,
      [&](const std::string& n) { l.notes.push_back(n); }, l.skipped, playback);
  return l;
}

void writeSubject(const TempDir& d) {
  d.write("SA04/D01_SA04_R01.txt", walkingText());
  d.write("SA04/F01_SA04_R01.txt", fallText());
  d.write("SA04/F02_SA04_R01.txt", "garbage\r\nnot,a,row;\r\n1,2,3;\r\n");  // beyond use
  d.write("SA04/F03_SA04_R01.txt", "");                                     // empty
  d.write("SA04/desktop.ini", "[.ShellClassInfo]\r\n");                     // not a trial
}

TEST(RecordedTrials, ASisFallVectorReachesTheModelAsEvalFallGivesItAfterTheDaemonsMounting) {
  // A walker whose IMU sits rotated on the chest: [fall] axis_map = "y -x z", tilted a little.
  FallConfig fc;
  ASSERT_TRUE(fc.axes.parse({"y", "-x", "z"}).empty());
  fc.mount_rpy_rad = Vec3(0.05, -0.1, 0.2);
  const Mat3 body_from_sensor = fc.predictorConfig().body_from_sensor;  // what the daemon applies
  const Mat3 eval_fall = predict::bodyFromSensor(predict::sisfallAxisMap(), Vec3::Zero());
  const Mat3 to_sensor = sensorFromSisFall(body_from_sensor);
  // Standing: SisFall reads −1 g on y; the model must see +1 g on body z.
  const Vec3 standing(0, -9.80665, 0);
  EXPECT_LT((body_from_sensor * (to_sensor * standing) - Vec3(0, 0, 9.80665)).norm(), 1e-12);
  const Vec3 v(1.5, -2.0, 7.0);  // any vector: x right, y down, z forward
  EXPECT_LT((body_from_sensor * (to_sensor * v) - eval_fall * v).norm(), 1e-12);
  EXPECT_LT((body_from_sensor * (to_sensor * v) - Vec3(7.0, -1.5, 2.0)).norm(), 1e-12);

  // The same through a loaded track: the impact sample, played, mounted, is eval-fall's.
  TempDir d;
  writeSubject(d);
  const Loaded l = load(d, 3.0, {body_from_sensor, 400.0}, {"F01"});
  ASSERT_EQ(l.cases.size(), 1u);
  const SisFallTrial fall = parsed(fallText());
  const msg::ImuSample played = l.cases[0].track->sample(2 * (600 + kImpact));
  const msg::ImuSample want = fall.sample(kImpact);
  EXPECT_LT((body_from_sensor * played.accel_mps2 - eval_fall * want.accel_mps2).norm(), 1e-4);
  EXPECT_LT((body_from_sensor * played.gyro_rps - eval_fall * want.gyro_rps).norm(), 1e-6);
}

TEST(RecordedTrials, LoadsWalkingThenTheEventAndSkipsWhatCannotBePlayed) {
  TempDir d;
  writeSubject(d);
  const Loaded l = load(d, 3.0);  // longer than the 2 s walking trial: it loops
  ASSERT_EQ(l.cases.size(), 2u);
  EXPECT_EQ(l.skipped, 2);  // F02 (malformed) and F03 (empty); desktop.ini is no trial
  auto noted = [&](const std::string& a, const std::string& b) {
    for (const auto& n : l.notes)
      if (n.find(a) != std::string::npos && n.find(b) != std::string::npos) return true;
    return false;
  };
  EXPECT_TRUE(noted("F02_SA04_R01.txt: skipped", "the first at line 1"));
  EXPECT_TRUE(noted("F03_SA04_R01.txt", "skipped"));

  const RecordedCase& walk = l.cases[0];
  EXPECT_EQ(walk.activity, "D01");
  EXPECT_FALSE(walk.fall);
  EXPECT_TRUE(std::isnan(walk.onset_s) && std::isnan(walk.impact_s));

  const RecordedCase& c = l.cases[1];
  EXPECT_EQ(c.subject, "SA04");
  EXPECT_EQ(c.activity, "F01");
  EXPECT_EQ(c.trial, 1);
  EXPECT_TRUE(c.fall);
  EXPECT_NE(c.walking_source.find("D01_SA04_R01.txt"), std::string::npos);
  EXPECT_NE(c.event_source.find("F01_SA04_R01.txt"), std::string::npos);
  EXPECT_DOUBLE_EQ(c.event_start_s, 3.0);
  EXPECT_DOUBLE_EQ(c.impact_s, 3.0 + kImpact / 200.0);
  EXPECT_DOUBLE_EQ(c.onset_s, 3.0 + kOnset / 200.0);

  // The track: walking looped for 3 s, then the fall from its first sample; 400 Hz.
  const SisFallTrial walking = parsed(walkingText());
  const SisFallTrial fall = parsed(fallText());
  const Mat3 r = sensorFromSisFall(Mat3::Identity());
  ASSERT_EQ(c.track->rateHz(), 400.0);
  EXPECT_EQ(c.track->sourceSize(), 600u + 600u);
  for (int i : {0, 1, 399, 400, 401, 599})  // 400: the loop starts over
    EXPECT_LT((c.track->sample(2 * i).accel_mps2 - r * walking.sample(i % 400).accel_mps2).norm(),
              1e-4)
        << i;
  for (int j : {0, 299, 300, kImpact, 599})
    EXPECT_LT((c.track->sample(2 * (600 + j)).accel_mps2 - r * fall.sample(j).accel_mps2).norm(),
              1e-4)
        << j;
  // Beyond the end the track holds the subject lying face down.
  EXPECT_EQ(c.track->sample(100000).accel_mps2, c.track->sample(c.track->size() - 1).accel_mps2);
}

TEST(RecordedTrials, TheOnsetRuleIsClampedToHalfASecondToASecondBeforeTheImpact) {
  SisFallTrial standing_then_hit;  // no quiet stretch lost: the onset falls to impact − 0.5 s
  for (int i = 0; i < 600; ++i)
    standing_then_hit.counts.push_back({0, i == 500 ? -3000 : -256, 0, 0, 0, 0});
  EXPECT_EQ(recordedOnsetIndex(standing_then_hit), 500 - 100);
  SisFallTrial long_free_fall;  // 2 s below 0.75 g: impact − 1 s
  for (int i = 0; i < 800; ++i)
    long_free_fall.counts.push_back({0, i < 200 ? -256 : (i == 600 ? -3000 : -50), 0, 0, 0, 0});
  EXPECT_EQ(recordedOnsetIndex(long_free_fall), 600 - 200);
  EXPECT_EQ(recordedOnsetIndex(parsed(fallText())), kOnset);
  SisFallTrial toppling;  // at 1 g, but the trunk turns at 1.5 rad/s from 0.8 s before the hit
  for (int i = 0; i < 600; ++i)
    toppling.counts.push_back({0, i == 500 ? -3000 : -256, 0, i >= 340 ? 1408 : 0, 0, 0});
  EXPECT_EQ(recordedOnsetIndex(toppling), 340);
}

TEST(RecordedTrials, AppliesTheTrackAndTheRecordedEventToTheSimulator) {
  TempDir d;
  writeSubject(d);
  const Loaded l = load(d, 3.0);
  ASSERT_EQ(l.cases.size(), 2u);
  sim::SimParams p;
  p.incoordination.enabled = true;
  applyRecorded(l.cases[1], p);
  EXPECT_FALSE(p.incoordination.enabled);
  EXPECT_EQ(p.recorded_imu, l.cases[1].track);
  ASSERT_TRUE(p.event_override.has_value());
  EXPECT_EQ(p.event_override->kind, sim::IncoordinationKind::kRecorded);
  EXPECT_DOUBLE_EQ(p.event_override->onset_s, l.cases[1].onset_s);
  EXPECT_DOUBLE_EQ(p.event_override->impactS(), l.cases[1].impact_s);
  sim::SimulatedWalker w(p);  // accepted: the track's rate is the IMU's
  msg::ImuSample s;
  ASSERT_TRUE(w.popImu(s));
  EXPECT_EQ(s.accel_mps2, l.cases[1].track->sample(0).accel_mps2);

  applyRecorded(l.cases[0], p);  // an activity: no event, the patient keeps walking
  EXPECT_EQ(p.event_override->kind, sim::IncoordinationKind::kNone);
}

TEST(RecordedTrials, RefusesSubjectsTheModelWasTrainedOnOrThatAreOutsideItsSplit) {
  TempDir d;
  int skipped = 0;
  try {
    loadRecordedCases(d.path().string(), {"SA04", "SA01"}, {}, 20.0, {}, skipped);
    FAIL() << "accepted a training subject";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SA01: the fall model was trained on this subject"),
              std::string::npos)
        << e.what();
  }
  try {
    loadRecordedCases(d.path().string(), {"SA20"}, {}, 20.0, {}, skipped);
    FAIL() << "accepted a subject outside the split";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SA20: not in the fall model's split"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(loadRecordedCases(d.path().string(), {"SA04"}, {"X1"}, 20.0, {}, skipped),
               std::invalid_argument);
  std::vector<std::string> notes;
  EXPECT_TRUE(loadRecordedCases(
                  d.path().string(), {"SA08"}, {}, 20.0,
                  [&](const std::string& n) { notes.push_back(n); }, skipped)
                  .empty());
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("SA08: no recordings under"), std::string::npos) << notes[0];
  const std::vector<std::string> subjects = recordedSubjects();
  EXPECT_EQ(subjects, (std::vector<std::string>{"SA04", "SA08", "SA13", "SE02", "SE08", "SA03",
                                                "SA09", "SA16", "SE07"}));
  for (const auto& s : subjects)
    EXPECT_TRUE(recordedSubjectProblem(s).empty()) << s;
}

// The real dataset, when WALKER_SISFALL_DIR names it (../shared/data/sisfall; never copied
// into the repository): every validation and test subject loads, and the onsets obey the rule.
TEST(RecordedTrials, LoadsTheValidationAndTestSubjectsOfTheRealDataset) {
  const char* dir = std::getenv("WALKER_SISFALL_DIR");
  if (!dir) GTEST_SKIP() << "WALKER_SISFALL_DIR not set";
  int skipped = 0, notes = 0;
  const auto t0 = std::chrono::steady_clock::now();
  const auto cases = loadRecordedCases(
      dir, {}, {}, 20.0, [&](const std::string&) { ++notes; }, skipped);
  const double load_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  int falls = 0, at_early = 0, at_late = 0;
  std::size_t samples = 0;
  for (const auto& c : cases) {
    samples += c.track->sourceSize();
    EXPECT_EQ(c.event_start_s, 20.0);
    if (!c.fall) continue;
    ++falls;
    EXPECT_GE(c.onset_s, c.impact_s - 1.0 - 1e-9) << c.event_source;
    EXPECT_LE(c.onset_s, c.impact_s - 0.5 + 1e-9) << c.event_source;
    at_early += std::abs(c.impact_s - c.onset_s - 1.0) < 1e-9 ? 1 : 0;
    at_late += std::abs(c.impact_s - c.onset_s - 0.5) < 1e-9 ? 1 : 0;
  }
  std::printf(
      "%zu cases (%d falls, %zu activities), %d skipped, %d notes, %.1f s, %.0f MB of "
      "tracks; onset clamped to impact - 1 s: %d, to impact - 0.5 s: %d\n",
      cases.size(), falls, cases.size() - static_cast<std::size_t>(falls), skipped, notes, load_s,
      static_cast<double>(samples) * 36e-6, at_early, at_late);
  EXPECT_GT(falls, 0);
}

// The real dataset to the shipped model, when WALKER_SISFALL_DIR is set: each case's event part,
// played at 400 Hz through a rotated walker IMU and the daemon's mounting, gets eval-fall's
// per-trial outcome on the 200 Hz file; the walking prefix before it is counted apart.
TEST(RecordedTrials, PlayedThroughTheMountingTheModelScoresTheTrialsAsEvalFallDoes) {
  const char* dir = std::getenv("WALKER_SISFALL_DIR");
  if (!dir) GTEST_SKIP() << "WALKER_SISFALL_DIR not set";
  const predict::FallModel model =
      loadFallModel(std::string(WALKER_SOURCE_DIR) + "/config/fall_model.bin");
  const FallEvaluation eval = evaluateFallDirectory(model, dir, recordedSubjects());
  std::map<std::string, const FallTrialResult*> by_file;
  for (const auto& r : eval.trials)
    by_file[r.subject + "/" + r.file] = &r;

  FallConfig fc;
  ASSERT_TRUE(fc.axes.parse({"y", "-x", "z"}).empty());
  fc.mount_rpy_rad = Vec3(0.05, -0.1, 0.2);
  predict::FallPredictor predictor(model, fc.predictorConfig());
  int skipped = 0;
  const auto cases = loadRecordedCases(dir, {}, {}, kRecordedWalkS, {}, skipped,
                                       {fc.predictorConfig().body_from_sensor});
  int same = 0, walking_alarms = 0;
  double lead_diff = 0.0;
  int leads = 0;
  for (const auto& c : cases) {
    const FallTrialResult* want =
        by_file.at(c.subject + "/" + c.event_source.substr(c.event_source.rfind('/') + 1));
    // The event alone, from its first sample, as eval-fall runs a file; then the whole track.
    const auto first = static_cast<std::int64_t>(std::llround(c.event_start_s * 400.0));
    auto run = [&](std::int64_t from, std::optional<std::int64_t>& onset_ns) {
      predictor.reset();
      for (std::int64_t k = from; k < c.track->size(); ++k) {
        msg::ImuSample smp = c.track->sample(k);
        smp.t_ns -= from * 2'500'000;
        const predict::FallUpdate u = predictor.push(smp);
        if (u.onset && !onset_ns) onset_ns = u.t_ns;
      }
    };
    std::optional<std::int64_t> onset, onset_whole;
    run(first, onset);
    std::optional<std::int64_t> impact;
    if (c.fall) impact = std::llround((c.impact_s - c.event_start_s) * 1e9);
    const predict::TrialScore got = predict::scoreTrial(c.fall, onset, impact);
    if (got.outcome == want->score.outcome)
      ++same;
    else
      std::printf("%s: %s played, %s by eval-fall\n", c.event_source.c_str(),
                  predict::toString(got.outcome), predict::toString(want->score.outcome));
    if (got.outcome == predict::TrialOutcome::kTruePositive &&
        want->score.outcome == predict::TrialOutcome::kTruePositive) {
      lead_diff += std::abs(got.lead_s - want->score.lead_s);
      ++leads;
    }
    run(0, onset_whole);
    walking_alarms += onset_whole && *onset_whole < first * 2'500'000 ? 1 : 0;
  }
  std::printf(
      "%zu cases: %d with eval-fall's outcome; mean |lead difference| %.1f ms over %d "
      "true positives; %d alarms during the 20 s walking prefix\n",
      cases.size(), same, leads ? 1e3 * lead_diff / leads : 0.0, leads, walking_alarms);
  EXPECT_GE(same, static_cast<int>(0.97 * static_cast<double>(cases.size())));
}

}  // namespace
}  // namespace walker::app
