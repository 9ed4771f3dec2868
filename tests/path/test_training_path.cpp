// The active-training path of paper 001 §4: x_d = y_d = t + 2e^{−0.5t}, θ_d = π/4.
#include "walker/path/training_path.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace walker::path {
namespace {

const TrainingPath kPaper(Vec2(2.0, 2.0), Vec2(1.0, 1.0), 0.5, std::numbers::pi / 4);

TEST(TrainingPath, IsThePapersPath) {
  for (double t : {0.0, 0.3, 1.0, 2.5, 7.0, 19.99}) {
    const PathSample s = kPaper.at(t);
    const double paper = t + 2.0 * std::exp(-0.5 * t);
    EXPECT_NEAR(s.pose.x(), paper, 1e-12) << t;
    EXPECT_NEAR(s.pose.y(), paper, 1e-12) << t;
    EXPECT_DOUBLE_EQ(s.pose.z(), std::numbers::pi / 4);
    EXPECT_NEAR(s.velocity.x(), 1.0 - std::exp(-0.5 * t), 1e-12) << t;
    EXPECT_NEAR(s.acceleration.y(), 0.5 * std::exp(-0.5 * t), 1e-12) << t;
    EXPECT_EQ(s.velocity.z(), 0.0);
  }
}

TEST(TrainingPath, StartsAtRestAndApproachesItsFinalVelocity) {
  EXPECT_EQ(kPaper.at(0.0).velocity.norm(), 0.0);  // V(0) = 0 of the paper's test case
  EXPECT_NEAR(kPaper.at(30.0).velocity.x(), 1.0, 1e-6);
  EXPECT_TRUE(std::isinf(kPaper.duration()));
}

TEST(TrainingPath, DerivativesAreConsistent) {
  const double h = 1e-5;
  for (double t = 0.01; t < 20.0; t += 0.37) {
    const PathSample a = kPaper.at(t - h), b = kPaper.at(t + h), s = kPaper.at(t);
    EXPECT_LT(((b.pose - a.pose) / (2 * h) - s.velocity).norm(), 1e-8) << t;
    EXPECT_LT(((b.velocity - a.velocity) / (2 * h) - s.acceleration).norm(), 1e-8) << t;
  }
}

TEST(TrainingPath, HoldsItsStartBeforeTimeZeroAndForNan) {
  for (double t : {-5.0, std::numeric_limits<double>::quiet_NaN()}) {
    const PathSample s = kPaper.at(t);
    EXPECT_EQ(s.pose, Vec3(2.0, 2.0, std::numbers::pi / 4));
    EXPECT_EQ(s.velocity, Vec3::Zero());
    EXPECT_EQ(s.acceleration, Vec3::Zero());
  }
}

TEST(TrainingPath, RefusesANonPositiveRateOrNonFiniteArguments) {
  EXPECT_THROW(TrainingPath(Vec2(0, 0), Vec2(1, 1), 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(TrainingPath(Vec2(0, 0), Vec2(1, 1), -1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(TrainingPath(Vec2(0, std::nan("")), Vec2(1, 1), 0.5, 0.0), std::invalid_argument);
  EXPECT_THROW(TrainingPath(Vec2(0, 0), Vec2(1, 1), 0.5, INFINITY), std::invalid_argument);
}

}  // namespace
}  // namespace walker::path
