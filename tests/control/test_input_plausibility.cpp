// Input plausibility (control/input_plausibility.hpp, issue 22): the camera pose's jump bound
// edge by edge — just within and just beyond it, the heading wrapped at ±π, the first pose and
// the first after a stale one accepted unjudged, the bound capped at the pose timeout — and the
// drives' agreement with the camera: the tolerance's edge and the time it must last.
#include "walker/control/input_plausibility.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <numbers>
#include <stdexcept>

namespace walker::control {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr std::int64_t kMs = 1'000'000;
constexpr double kTimeout = 0.1;  // supervisor.pose_timeout_s

TEST(PosePlausibility, TheBoundIsTheFastestMotionOverTheIntervalPlusTheMargin) {
  const PlausibilityParams p;  // 2 m/s, 2 rad/s, 0.05 m, 0.1 rad
  EXPECT_DOUBLE_EQ(posePositionBound(p, 0.01), 0.07);
  EXPECT_DOUBLE_EQ(poseHeadingBound(p, 0.01), 0.12);
  EXPECT_DOUBLE_EQ(posePositionBound(p, 0.0), 0.05);
}

TEST(PosePlausibility, AStepJustWithinTheBoundIsAcceptedJustBeyondIsRefused) {
  PosePlausibility check{PlausibilityParams{}};
  ASSERT_TRUE(check.accept(Vec3(20.0, 0.0, 0.0), 0, kTimeout));  // the first: nothing to judge
  // 10 ms later: 0.07 m and 0.12 rad.
  EXPECT_TRUE(check.accept(Vec3(20.0 + 0.0699, 0.0, 0.0), 10 * kMs, kTimeout));
  EXPECT_FALSE(check.accept(Vec3(20.0699 + 0.0701, 0.0, 0.0), 20 * kMs, kTimeout));
  EXPECT_TRUE(check.accept(Vec3(20.0699, 0.0, 0.1199), 20 * kMs, kTimeout));
  EXPECT_FALSE(check.accept(Vec3(20.0699, 0.0, 0.1199 + 0.1201), 30 * kMs, kTimeout));
  EXPECT_EQ(check.refused(), 2u);
}

TEST(PosePlausibility, TheDistanceIsInThePlaneOfBothAxes) {
  PosePlausibility check{PlausibilityParams{}};
  check.accept(Vec3::Zero(), 0, kTimeout);
  // 0.05 m along x and y each: 0.0707 m > 0.07 m.
  EXPECT_FALSE(check.accept(Vec3(0.05, 0.05, 0.0), 10 * kMs, kTimeout));
  EXPECT_TRUE(check.accept(Vec3(0.049, 0.049, 0.0), 10 * kMs, kTimeout));
}

TEST(PosePlausibility, TheHeadingIsComparedWrappedAcrossPlusMinusPi) {
  PosePlausibility check{PlausibilityParams{}};
  check.accept(Vec3(0.0, 0.0, kPi - 0.05), 0, kTimeout);
  EXPECT_TRUE(check.accept(Vec3(0.0, 0.0, -kPi + 0.05), 10 * kMs, kTimeout));  // 0.1 rad on
  EXPECT_TRUE(check.accept(Vec3(0.0, 0.0, kPi - 0.05 + 4.0 * kPi), 20 * kMs, kTimeout));
  EXPECT_FALSE(check.accept(Vec3(0.0, 0.0, kPi - 0.05 + kPi / 2.0), 30 * kMs, kTimeout));  // 90°
  EXPECT_EQ(check.refused(), 1u);
}

TEST(PosePlausibility, ARefusedPoseLeavesTheReferenceWhereItWas) {
  PosePlausibility check{PlausibilityParams{}};
  check.accept(Vec3(1.0, 1.0, 0.0), 0, kTimeout);
  EXPECT_FALSE(check.accept(Vec3(1.5, 1.0, 0.0), 10 * kMs, kTimeout));  // a 0.5 m jump
  // ... and back: judged against the pose before the jump, 20 ms on.
  EXPECT_TRUE(check.accept(Vec3(1.01, 1.0, 0.0), 20 * kMs, kTimeout));
  // Judged against a jumped pose the return would have been refused.
  EXPECT_FALSE(check.accept(Vec3(1.5, 1.0, 0.0), 30 * kMs, kTimeout));
}

TEST(PosePlausibility, TheBoundStopsGrowingAtThePoseTimeout) {
  PosePlausibility check{PlausibilityParams{}};
  check.accept(Vec3::Zero(), 0, kTimeout);
  // 10 s later the bound is that of 0.1 s: 0.25 m, 0.3 rad. A jump that persists is never
  // waited into plausibility.
  EXPECT_FALSE(check.accept(Vec3(0.2501, 0.0, 0.0), 10'000 * kMs, kTimeout));
  EXPECT_FALSE(check.accept(Vec3(0.0, 0.0, 0.3001), 10'000 * kMs, kTimeout));
  EXPECT_TRUE(check.accept(Vec3(0.2499, 0.0, 0.2999), 10'000 * kMs, kTimeout));
  // A receipt time before the reference's is judged as simultaneous: the margin alone.
  EXPECT_FALSE(check.accept(Vec3(0.2499 + 0.0501, 0.0, 0.2999), 9'000 * kMs, kTimeout));
}

TEST(PosePlausibility, TheFirstPoseAndTheFirstAfterAStaleOneAreAcceptedUnjudged) {
  PosePlausibility check{PlausibilityParams{}};
  EXPECT_TRUE(check.accept(Vec3(100.0, -50.0, 3.0), 0, kTimeout));
  EXPECT_FALSE(check.accept(Vec3(0.0, 0.0, 0.0), 10 * kMs, kTimeout));
  check.forget();  // the cycle reported the pose stale
  EXPECT_TRUE(check.accept(Vec3(0.0, 0.0, 0.0), 20 * kMs, kTimeout));
  EXPECT_EQ(check.refused(), 1u);
}

TEST(PlausibilityParams, EachBadValueIsNamed) {
  PlausibilityParams p;
  EXPECT_TRUE(p.validate().empty());
  p.pose_max_speed_mps = 0.0;
  EXPECT_EQ(p.validate(), "pose_max_speed_mps must be > 0, got 0");
  p = {};
  p.pose_margin_rad = -0.1;
  EXPECT_EQ(p.validate(), "pose_margin_rad must be >= 0, got -0.1");
  p = {};
  p.drive_disagreement_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(p.validate().find("drive_disagreement_s must be > 0"), std::string::npos);
  EXPECT_THROW(PosePlausibility{p}, std::invalid_argument);
  EXPECT_THROW(DriveAgreement{p}, std::invalid_argument);
}

TEST(DriveAgreement, ADisagreementJustWithinTheToleranceNeverStops) {
  DriveAgreement check{PlausibilityParams{}};  // 0.1 m/s for longer than 0.2 s
  const Vec4 implied(0.3, 0.0, -0.3, 0.0);
  for (int k = 0; k < 1000; ++k)
    ASSERT_FALSE(check.update(implied + Vec4(0.0, 0.0999, 0.0, 0.0), implied, true, 0.01)) << k;
  EXPECT_NEAR(check.disagreementMps(), 0.0999, 1e-12);
}

TEST(DriveAgreement, JustBeyondTheToleranceItStopsOnceItLastedLongerThanItsTime) {
  DriveAgreement check{PlausibilityParams{}};
  const Vec4 implied(0.3, 0.0, -0.3, 0.0);
  const Vec4 frozen = implied + Vec4(0.0, 0.0, -0.1001, 0.0);
  for (int k = 1; k <= 20; ++k)  // 0.20 s: not longer than drive_disagreement_s
    ASSERT_FALSE(check.update(frozen, implied, true, 0.01)) << k;
  EXPECT_TRUE(check.update(frozen, implied, true, 0.01));  // the 21st period: 0.21 s
}

TEST(DriveAgreement, AnAgreeingOrUnjudgedPeriodStartsTheTimeAgain) {
  DriveAgreement check{PlausibilityParams{}};
  const Vec4 implied = Vec4::Constant(0.2);
  const Vec4 off = Vec4::Constant(0.5);
  for (int k = 0; k < 20; ++k)
    check.update(off, implied, true, 0.01);
  EXPECT_FALSE(check.update(implied, implied, true, 0.01));  // agreement: from zero again
  for (int k = 0; k < 20; ++k)
    ASSERT_FALSE(check.update(off, implied, true, 0.01));
  EXPECT_FALSE(check.update(off, implied, false, 0.01));  // the camera stale: not judged
  for (int k = 0; k < 20; ++k)
    ASSERT_FALSE(check.update(off, implied, true, 0.01));
  EXPECT_TRUE(check.update(off, implied, true, 0.01));
}

}  // namespace
}  // namespace walker::control
