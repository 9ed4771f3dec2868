// FallPredictor, the per-sample entry point of the loop: allocation-free, resampling, mounting,
// invalid input and dropouts, alarm reporting.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include "alloc_counter.hpp"
#include "fall_fixtures.hpp"
#include "walker/predict/fall_predictor.hpp"
#include "walker/predict/imu_mounting.hpp"

namespace walker::predict {
namespace {

constexpr std::int64_t kMs = 1'000'000;

msg::ImuSample sampleAt(std::int64_t t_ns, double phase) {
  msg::ImuSample s;
  s.t_ns = t_ns;
  s.accel_mps2 = Vec3(std::sin(phase), 0.5 * std::cos(phase), 9.81 + std::sin(2 * phase));
  s.gyro_rps = Vec3(0.1 * std::cos(phase), 0.2 * std::sin(phase), 0.05);
  return s;
}

std::unique_ptr<FallPredictor> predictor(std::uint64_t seed = 3,
                                         const FallPredictorConfig& cfg = {}) {
  return std::make_unique<FallPredictor>(testing::randomModel(seed), cfg);
}

/// Streams `n` samples at `rate_hz` and returns the probability after every model step.
std::vector<float> stream(FallPredictor& p, int n, double rate_hz, std::int64_t t0 = 0) {
  std::vector<float> out;
  const auto period = static_cast<std::int64_t>(std::llround(1e9 / rate_hz));
  for (int i = 0; i < n; ++i) {
    const FallUpdate u = p.push(sampleAt(t0 + i * period, 0.05 * i * 200.0 / rate_hz));
    if (u.status == FallStatus::kStepped) out.push_back(u.probability);
  }
  return out;
}

TEST(FallPredictor, PushAllocatesNothingAtAnyStatus) {
  auto p = predictor();
  msg::ImuSample bad = sampleAt(0, 0);
  bad.gyro_rps.x() = std::numeric_limits<double>::quiet_NaN();
  float sink = 0.0F;
  walker::test::AllocationCounter counter;
  std::int64_t t = 0;
  for (int i = 0; i < 4000; ++i, t += 2'500'000) {
    msg::ImuSample s = sampleAt(t, 0.01 * i);
    if (i % 997 == 0) s = bad;          // invalid input
    if (i % 1500 == 0) t += 500 * kMs;  // a dropout: gap reset
    if (i % 700 == 0) t += 45 * kMs;    // a short dropout: held steps
    s.t_ns = t;
    sink += p->push(s).probability;
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_GT(p->counters().invalid_samples, 0u);
  EXPECT_GT(p->counters().gap_resets, 0u);
  EXPECT_GT(p->counters().held_steps, 0u);
}

TEST(FallPredictor, RunsOneModelStepPerModelPeriodAtEitherImuRate) {
  auto a = predictor();
  auto b = predictor();
  // 2 s: 200 Hz gives 99 complete periods (the last is never closed), 400 Hz as many.
  EXPECT_EQ(stream(*a, 400, 200.0).size(), 99u);
  EXPECT_EQ(stream(*b, 800, 400.0).size(), 99u);
  EXPECT_EQ(a->counters().steps, 99u);
}

TEST(FallPredictor, MatchesTheReferenceNetworkOnBlockAveragedInput) {
  const FallModel model = testing::randomModel(5);
  FallPredictor p(model, {});
  std::vector<std::vector<double>> blocks;
  std::vector<double> acc(6, 0.0);
  std::vector<float> got;
  for (int i = 0; i < 400; ++i) {
    const msg::ImuSample s = sampleAt(i * 5 * kMs, 0.05 * i);
    const FallUpdate u = p.push(s);
    if (u.status == FallStatus::kStepped) got.push_back(u.probability);
    for (int k = 0; k < 3; ++k) {
      acc[k] += s.accel_mps2(k) / 4.0;
      acc[3 + k] += s.gyro_rps(k) / 4.0;
    }
    if (i % 4 == 3) {
      blocks.push_back(acc);
      acc.assign(6, 0.0);
    }
  }
  const auto ref = testing::referenceProbabilities(model, testing::referenceFeatures(blocks, 50.0));
  ASSERT_EQ(got.size(), 99u);
  for (std::size_t k = 0; k < got.size(); ++k)
    ASSERT_NEAR(got[k], ref[k], 1e-5) << "step " << k;
}

TEST(FallPredictor, NanOrInfReportsInvalidInputResetsAndNeverOutputsNan) {
  auto p = predictor();
  stream(*p, 300, 200.0);
  for (double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(), -1e9}) {
    msg::ImuSample s = sampleAt(10'000 * kMs, 0);
    s.accel_mps2.y() = bad;
    const FallUpdate u = p->push(s);
    EXPECT_EQ(u.status, FallStatus::kInvalidInput);
    EXPECT_EQ(u.probability, 0.0F);
    EXPECT_FALSE(u.alarm);
    EXPECT_FALSE(std::isnan(p->probability()));
  }
  EXPECT_EQ(p->counters().invalid_samples, 3u);
  // After the reset the predictor is exactly a fresh one: same outputs on the same samples.
  auto fresh = predictor();
  const std::int64_t t0 = 20'000 * kMs;
  EXPECT_EQ(stream(*p, 200, 200.0, t0), stream(*fresh, 200, 200.0, t0));
}

TEST(FallPredictor, ARateBeyondAnyImuRangeIsInvalid) {
  auto p = predictor();
  msg::ImuSample s = sampleAt(0, 0);
  s.gyro_rps.z() = 150.0;  // rad/s: no IMU of this class reports it; a decoding fault
  EXPECT_EQ(p->push(s).status, FallStatus::kInvalidInput);
  s.gyro_rps.z() = 30.0;  // 1720 °/s: a real (violent) rotation
  EXPECT_EQ(p->push(s).status, FallStatus::kAbsorbed);
}

TEST(FallPredictor, TimeRunningBackwardsIsInvalidInput) {
  auto p = predictor();
  p->push(sampleAt(100 * kMs, 0));
  EXPECT_EQ(p->push(sampleAt(99 * kMs, 0)).status, FallStatus::kInvalidInput);
}

TEST(FallPredictor, ALongDropoutResetsAndAShortOneHoldsTheInput) {
  auto p = predictor();
  stream(*p, 100, 200.0);
  FallUpdate u = p->push(sampleAt(500 * kMs + 60 * kMs, 0));  // 60 ms after the last sample
  EXPECT_EQ(u.status, FallStatus::kStepped);
  EXPECT_GT(u.steps, 1);                  // the held periods keep the model at its rate
  u = p->push(sampleAt(5'000 * kMs, 0));  // 4.4 s of silence
  EXPECT_EQ(u.status, FallStatus::kGapReset);
  EXPECT_EQ(p->counters().gap_resets, 1u);
  // The network, the features (jerk, tilt average) and the alarm start afresh with that sample.
  auto fresh = predictor();
  fresh->push(sampleAt(5'000 * kMs, 0));
  const std::int64_t t0 = 5'005 * kMs;
  EXPECT_EQ(stream(*p, 200, 200.0, t0), stream(*fresh, 200, 200.0, t0));
}

TEST(FallPredictor, TheMountingRotationIsAppliedBeforeTheNetwork) {
  // A sensor mounted as SisFall's belt sensor (body = (z, −x, −y)), fed sensor-frame samples,
  // must give what an unrotated predictor gives on the same samples in the body frame.
  FallPredictorConfig cfg;
  cfg.body_from_sensor = bodyFromSensor(sisfallAxisMap(), Vec3::Zero());
  auto rotated = predictor(4, cfg);
  auto plain = predictor(4);
  for (int i = 0; i < 200; ++i) {
    msg::ImuSample body = sampleAt(i * 5 * kMs, 0.05 * i);
    msg::ImuSample sensor = body;
    sensor.accel_mps2 = cfg.body_from_sensor.transpose() * body.accel_mps2;
    sensor.gyro_rps = cfg.body_from_sensor.transpose() * body.gyro_rps;
    ASSERT_EQ(rotated->push(sensor).probability, plain->push(body).probability);
  }
}

TEST(FallPredictor, RaisesTheAlarmOnceAndReportsItsOnset) {
  FallModel m = testing::randomModel(6);
  // Make the network certain: a huge fc bias towards "fall".
  m.weights[m.weights.size() - 1] = 50.0F;
  m.guard = {0.5, 0.1, 0.25, 1.0};  // debounce 0.1 s = 6 model steps
  FallPredictor p(m, {});
  int onsets = 0;
  std::int64_t onset_t = -1;
  for (int i = 0; i < 200; ++i) {
    const FallUpdate u = p.push(sampleAt(i * 5 * kMs, 0.05 * i));
    if (u.onset) {
      ++onsets;
      onset_t = u.t_ns;
    }
  }
  EXPECT_EQ(onsets, 1);
  EXPECT_EQ(onset_t, 6 * 20 * kMs);  // the 6th step is decided when period 6 begins
  EXPECT_TRUE(p.alarmActive());
  EXPECT_EQ(p.counters().alarms, 1u);
}

TEST(FallPredictor, AMismatchingModelOrConfigurationIsRefusedAtConstruction) {
  FallModel m = testing::randomModel(1);
  m.hidden1 = 64;
  try {
    FallPredictor p(m, {});
    FAIL() << "accepted a 64-unit model";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("hidden1 is 64, this build is compiled for 32"),
              std::string::npos)
        << e.what();
  }
  FallPredictorConfig cfg;
  cfg.body_from_sensor(0, 0) = -1.0;  // a mirror
  EXPECT_THROW(FallPredictor(testing::randomModel(1), cfg), std::invalid_argument);
}

}  // namespace
}  // namespace walker::predict
