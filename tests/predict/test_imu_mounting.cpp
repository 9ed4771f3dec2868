// IMU mounting: axis maps, mirrored maps refused, the SisFall belt sensor's frame.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/LU>

#include "walker/predict/imu_mounting.hpp"

namespace walker::predict {
namespace {

TEST(AxisMap, ParsesSignedAxes) {
  AxisMap m;
  ASSERT_EQ(m.parse({"z", "-x", "-y"}), "");
  EXPECT_TRUE(m.matrix().isApprox(sisfallAxisMap().matrix()));
  ASSERT_EQ(m.parse({"+x", "+y", "+z"}), "");
  EXPECT_TRUE(m.matrix().isIdentity());
}

TEST(AxisMap, RefusesUnknownRepeatedAndMirroredAxes) {
  AxisMap m;
  EXPECT_NE(m.parse({"x", "w", "z"}).find("body y: \"w\""), std::string::npos);
  EXPECT_NE(m.parse({"x", "x", "z"}).find("once"), std::string::npos);
  EXPECT_NE(m.parse({"x", "y", "-z"}).find("mirrors"), std::string::npos);
  EXPECT_TRUE(m.matrix().isIdentity());  // a refused parse leaves the map unchanged
}

TEST(SisFallAxisMap, AStandingSubjectsGravityPointsUpAndAForwardFallTipsForward) {
  const Mat3 r = bodyFromSensor(sisfallAxisMap(), Vec3::Zero());
  // Standing: the belt sensor reads −1 g on its y axis (y points down).
  EXPECT_TRUE((r * Vec3(0, -9.81, 0)).isApprox(Vec3(0, 0, 9.81)));
  // Lying face down after a forward fall: −1 g on z (z points forward, now down).
  EXPECT_TRUE((r * Vec3(0, 0, -9.81)).isApprox(Vec3(-9.81, 0, 0)));
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
}

TEST(BodyFromSensor, AppliesTheMountingRotationAfterTheMap) {
  // A sensor pitched 90° nose-down on the chest: its x reads what the body's −z would.
  const Mat3 r = bodyFromSensor(AxisMap{}, Vec3(0, std::acos(-1.0) / 2, 0));
  EXPECT_TRUE((r * Vec3(1, 0, 0)).isApprox(Vec3(0, 0, -1), 1e-12));
}

}  // namespace
}  // namespace walker::predict
