// IMU rate → model rate: block averages on a clock-aligned grid, emission times, dropouts.
#include <gtest/gtest.h>

#include "walker/predict/imu_resampler.hpp"

namespace walker::predict {
namespace {

using S = ImuResampler::Sample;
constexpr std::int64_t kMs = 1'000'000;

TEST(ImuResampler, AveragesEachPeriodAndEmitsItWhenTheNextBegins) {
  ImuResampler r(20 * kMs, 5);
  // 200 Hz: samples 0..3 are period 0; sample 4 (t = 20 ms) completes it.
  for (int i = 0; i < 4; ++i)
    ASSERT_EQ(r.push(i * 5 * kMs, S::Constant(i)), ImuResampler::Status::kAbsorbed);
  ASSERT_EQ(r.push(20 * kMs, S::Constant(10)), ImuResampler::Status::kEmitted);
  EXPECT_EQ(r.steps(), 1);
  EXPECT_EQ(r.emittedAt(), 20 * kMs);
  EXPECT_DOUBLE_EQ(r.average()(0), 1.5);  // (0 + 1 + 2 + 3) / 4
}

TEST(ImuResampler, FourHundredHertzAveragesEightSamples) {
  ImuResampler r(20 * kMs, 5);
  int emitted = 0;
  for (int i = 0; i <= 80; ++i) {
    if (r.push(i * 2'500'000LL, S::Constant(i)) == ImuResampler::Status::kEmitted) {
      ++emitted;
      EXPECT_DOUBLE_EQ(r.average()(3), (i - 8) + 3.5);  // mean of the previous 8 indices
    }
  }
  EXPECT_EQ(emitted, 10);
}

TEST(ImuResampler, JitteredTimeStampsStillBinByTheClock) {
  ImuResampler r(20 * kMs, 5);
  r.push(0, S::Constant(1));
  r.push(19 * kMs, S::Constant(3));  // late but inside period 0
  ASSERT_EQ(r.push(21 * kMs, S::Constant(7)), ImuResampler::Status::kEmitted);
  EXPECT_DOUBLE_EQ(r.average()(0), 2.0);
}

TEST(ImuResampler, AShortDropoutHoldsTheLastAverageForTheEmptyPeriods) {
  ImuResampler r(20 * kMs, 5);
  r.push(0, S::Constant(2));
  ASSERT_EQ(r.push(75 * kMs, S::Constant(4)), ImuResampler::Status::kEmitted);  // period 3
  EXPECT_EQ(r.steps(), 3);  // period 0 plus the empty periods 1 and 2
  EXPECT_DOUBLE_EQ(r.average()(0), 2.0);
}

TEST(ImuResampler, ALongDropoutIsAGapAndStartsAfresh) {
  ImuResampler r(20 * kMs, 5);
  r.push(0, S::Constant(2));
  ASSERT_EQ(r.push(200 * kMs, S::Constant(4)), ImuResampler::Status::kGap);  // 9 empty periods
  ASSERT_EQ(r.push(220 * kMs, S::Constant(6)), ImuResampler::Status::kEmitted);
  EXPECT_DOUBLE_EQ(r.average()(0), 4.0);  // only the sample after the gap
}

TEST(ImuResampler, TimeRunningBackwardsIsRefused) {
  ImuResampler r(20 * kMs, 5);
  r.push(10 * kMs, S::Constant(1));
  EXPECT_EQ(r.push(9 * kMs, S::Constant(1)), ImuResampler::Status::kBackwards);
  EXPECT_EQ(r.push(10 * kMs, S::Constant(1)), ImuResampler::Status::kAbsorbed);  // equal is fine
}

TEST(ImuResampler, NegativeClockTimesBinByFloor) {
  ImuResampler r(20 * kMs, 5);
  r.push(-1, S::Constant(1));  // period −1
  EXPECT_EQ(r.push(0, S::Constant(1)), ImuResampler::Status::kEmitted);
}

}  // namespace
}  // namespace walker::predict
