// Tracking-only controller: limits, invalid input, real-time properties.
#include "walker/control/tracking_controller.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "alloc_counter.hpp"
#include "walker/util/rng.hpp"

namespace walker::control {
namespace {

const model::RobotModel kModel{model::RobotParams{}};

ControllerInput farFromThePath() {
  ControllerInput in;
  in.desired.pose = Vec3(5, -3, 1);
  in.desired.velocity = Vec3(0.5, 0, 0);
  return in;
}

TEST(TrackingController, NeverExceedsForceOrRateLimits) {
  ForceLimits limits;
  TrackingController c(kModel, {}, limits);
  Vec4 last = Vec4::Zero();
  for (int k = 0; k < 500; ++k) {
    const ControllerOutput out = c.update(farFromThePath());
    EXPECT_EQ(out.status, ControlStatus::kOk);
    EXPECT_LE(out.force_n.cwiseAbs().maxCoeff(), limits.max_force_n);
    EXPECT_LE((out.force_n - last).cwiseAbs().maxCoeff(), limits.max_rate_nps * 0.01 + 1e-9);
    last = out.force_n;
  }
  EXPECT_DOUBLE_EQ(last.cwiseAbs().maxCoeff(), limits.max_force_n);  // it did saturate
}

TEST(TrackingController, OnThePathAtRestCommandsNothing) {
  TrackingController c(kModel, {}, {});
  ControllerInput in;
  const ControllerOutput out = c.update(in);
  EXPECT_EQ(out.force_n, Vec4::Zero());
}

TEST(TrackingController, NonFiniteInputIsReportedAndForcesRampToZero) {
  TrackingController c(kModel, {}, {});
  for (int k = 0; k < 200; ++k)
    c.update(farFromThePath());
  ControllerInput bad = farFromThePath();
  bad.velocity.y() = std::numeric_limits<double>::quiet_NaN();
  Vec4 last = c.update(farFromThePath()).force_n;
  ASSERT_GT(last.norm(), 10.0);
  for (int k = 0; k < 20; ++k) {
    const ControllerOutput out = c.update(bad);
    EXPECT_EQ(out.status, ControlStatus::kInvalidInput);
    EXPECT_TRUE(out.force_n.allFinite());
    EXPECT_LE(out.force_n.cwiseAbs().maxCoeff(), last.cwiseAbs().maxCoeff());
    EXPECT_LE((out.force_n - last).cwiseAbs().maxCoeff(), 6.0 + 1e-9);
    last = out.force_n;
  }
  EXPECT_EQ(last, Vec4::Zero());
}

TEST(TrackingController, UpdateAllocatesNothing) {
  TrackingController c(kModel, {}, {});
  util::Rng rng(1);
  ControllerInput in = farFromThePath();
  walker::test::AllocationCounter counter;
  for (int k = 0; k < 10000; ++k) {
    in.pose.x() = rng.uniform(-1, 1);
    in.velocity.z() = rng.uniform(-1, 1);
    c.update(in);
  }
  EXPECT_EQ(counter.count(), 0u);
}

TEST(AllocationCounter, SeesAllocations) {
  // The counter itself must be able to fail: an allocation inside its scope is counted.
  walker::test::AllocationCounter counter;
  auto* p = new int(3);
  asm volatile("" : : "g"(p) : "memory");  // the compiler may not elide the pair
  delete p;
  EXPECT_GE(counter.count(), 1u);
}

TEST(ForceLimits, RateLimitAppliesBeforeSaturation) {
  ForceLimits l;
  const Vec4 out = limitForce(Vec4(100, -100, 0, 59), Vec4(58, -58, 30, 0), l, 0.01);
  EXPECT_DOUBLE_EQ(out[0], 60.0);  // rate would allow 64, saturation caps at 60
  EXPECT_DOUBLE_EQ(out[1], -60.0);
  EXPECT_DOUBLE_EQ(out[2], 24.0);  // 30 − 600 N/s × 10 ms
  EXPECT_DOUBLE_EQ(out[3], 6.0);
}

}  // namespace
}  // namespace walker::control
