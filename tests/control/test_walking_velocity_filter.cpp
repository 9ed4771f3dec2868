// The patient's walking velocity from the IR trunk speed: a stride-long mean of the departure
// from the prescribed velocity.
#include "walker/control/walking_velocity_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "alloc_counter.hpp"
#include "walker/util/rng.hpp"

namespace walker::control {
namespace {

constexpr double kT = 0.01;
constexpr std::size_t kWindow = 105;  // 1.05 s: one stride at a 1.9 Hz cadence

TEST(WalkingVelocityFilter, RemovesTheGaitOfOneStrideExactly) {
  WalkingVelocityFilter f(kWindow);
  const double stride_hz = 1.0 / (kWindow * kT);
  double worst = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const double t = i * kT;
    const Vec3 prescribed(1.0 - std::exp(-0.5 * t), 0.3, 0.0);
    // sway at the stride frequency, surge at the step frequency (twice), yaw sway
    const double w = 2.0 * std::numbers::pi * stride_hz * t;
    const Vec3 gait(0.15 * std::sin(2.0 * w) + 0.08 * std::cos(w), 0.1 * std::sin(w + 1.0),
                    0.15 * std::cos(w));
    const Vec3 est = f.update(prescribed + gait, prescribed);
    if (i >= static_cast<int>(kWindow)) worst = std::max(worst, (est - prescribed).norm());
  }
  EXPECT_LT(worst, 1e-12);
}

TEST(WalkingVelocityFilter, HasNoLagOnThePrescribedPart) {
  WalkingVelocityFilter f(kWindow);
  for (int i = 0; i < 500; ++i) {
    const Vec3 prescribed = Vec3::Constant(0.002 * i);      // a ramp
    const Vec3 patient = prescribed - Vec3::Constant(0.1);  // 0.1 m/s slower, throughout
    const Vec3 est = f.update(patient, prescribed);
    EXPECT_NEAR(est.x(), patient.x(), 1e-12) << i;
  }
}

TEST(WalkingVelocityFilter, FollowsAPatientWhoSlowsDownWithinOneWindow) {
  WalkingVelocityFilter f(kWindow);
  const Vec3 prescribed = Vec3::Constant(0.8);
  for (int i = 0; i < 300; ++i)
    f.update(prescribed, prescribed);
  Vec3 est;
  for (std::size_t i = 0; i < kWindow; ++i)
    est = f.update(Vec3::Constant(0.4), prescribed);  // fatigue: half the speed
  EXPECT_NEAR(est.x(), 0.4, 1e-12);
}

TEST(WalkingVelocityFilter, RunningSumDoesNotDriftOverAnHourOfNoise) {
  WalkingVelocityFilter f(kWindow);
  util::Rng rng(3);
  std::array<double, kWindow> last{};
  Vec3 est;
  const int n = 360000;  // one hour at 100 Hz
  for (int i = 0; i < n; ++i) {
    const double v = 100.0 + rng.normal();  // a large offset makes rounding show
    last[static_cast<std::size_t>(i) % kWindow] = v;
    est = f.update(Vec3::Constant(v), Vec3::Zero());
  }
  double exact = 0.0;
  for (double v : last)
    exact += v;
  EXPECT_NEAR(est.x(), exact / kWindow, 1e-11);
}

TEST(WalkingVelocityFilter, PassesThroughWithoutAWindow) {
  WalkingVelocityFilter f(0);
  EXPECT_EQ(f.update(Vec3(0.3, 0.2, 0.1), Vec3::Zero()), Vec3(0.3, 0.2, 0.1));
}

TEST(WalkingVelocityFilter, ANonFiniteSampleDoesNotPoisonTheWindow) {
  WalkingVelocityFilter f(kWindow);
  for (int i = 0; i < 200; ++i)
    f.update(Vec3::Constant(0.5), Vec3::Constant(0.5));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isnan(f.update(Vec3(nan, 0.5, 0.5), Vec3::Constant(0.5)).x()));
  EXPECT_EQ(f.update(Vec3::Constant(0.5), Vec3::Constant(0.5)), Vec3::Constant(0.5));
}

TEST(WalkingVelocityFilter, RefusesAWindowAboveItsCapacity) {
  EXPECT_THROW(WalkingVelocityFilter(WalkingVelocityFilter::kMaxWindow + 1), std::invalid_argument);
  EXPECT_NO_THROW(WalkingVelocityFilter(WalkingVelocityFilter::kMaxWindow));
}

TEST(WalkingVelocityFilter, UpdateAllocatesNothing) {
  WalkingVelocityFilter f(kWindow);
  walker::test::AllocationCounter count;
  for (int i = 0; i < 1000; ++i)
    f.update(Vec3::Constant(0.001 * i), Vec3::Zero());
  EXPECT_EQ(count.count(), 0u);
}

}  // namespace
}  // namespace walker::control
