// Prescribed paths: the paper's ellipse, lines, sampled paths.
#include "walker/path/path.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace walker::path {
namespace {

void expectDerivativesConsistent(const Path& p, double t0, double t1) {
  const double h = 1e-5;
  for (double t = t0; t < t1; t += (t1 - t0) / 37) {
    const PathSample a = p.at(t - h), b = p.at(t + h), s = p.at(t);
    EXPECT_LT(((b.pose - a.pose) / (2 * h) - s.velocity).norm(), 1e-5) << t;
    EXPECT_LT(((b.velocity - a.velocity) / (2 * h) - s.acceleration).norm(), 1e-4) << t;
  }
}

TEST(EllipsePath, IsPaperEquation35AtPaceOne) {
  const EllipsePath p(20, 10, 1.0, std::numbers::pi / 4);
  const PathSample s = p.at(0);
  EXPECT_NEAR(s.pose.x(), 20, 1e-12);
  EXPECT_NEAR(s.pose.y(), 0, 1e-12);
  EXPECT_NEAR(s.pose.z(), std::numbers::pi / 4, 1e-12);
  EXPECT_NEAR(s.velocity.y(), 1.0, 1e-12);          // the paper's Ẋ(0) = [0, 1, 0]
  const PathSample q = p.at(5 * std::numbers::pi);  // a quarter period: t/10 = π/2
  EXPECT_NEAR(q.pose.x(), 0, 1e-9);
  EXPECT_NEAR(q.pose.y(), 10, 1e-9);
  EXPECT_NEAR(q.velocity.norm(), 2.0, 1e-9);  // why the default pace is slower
  expectDerivativesConsistent(p, 0, 60);
}

TEST(EllipsePath, DefaultPaceStaysUnderHalfAMetrePerSecond) {
  const EllipsePath p(20, 10, 4.0, std::numbers::pi / 4);
  double vmax = 0;
  for (double t = 0; t < 260; t += 0.1)
    vmax = std::max(vmax, p.at(t).velocity.norm());
  EXPECT_NEAR(vmax, 0.5, 1e-4);
  EXPECT_NEAR(p.at(0).velocity.y(), 0.25, 1e-12);
}

TEST(LinePath, WalksAtItsSpeedAndStopsAtTheEnd) {
  const LinePath p(Vec2(1, 2), std::numbers::pi / 2, 0.5, 3.0, 0.3);
  EXPECT_DOUBLE_EQ(p.duration(), 6.0);
  EXPECT_NEAR(p.at(2).pose.y(), 3.0, 1e-12);
  EXPECT_NEAR(p.at(2).velocity.y(), 0.5, 1e-12);
  EXPECT_NEAR(p.at(100).pose.y(), 5.0, 1e-12);
  EXPECT_EQ(p.at(100).velocity, Vec3::Zero());
  EXPECT_THROW(LinePath(Vec2::Zero(), 0, 0.0, 1, 0), std::invalid_argument);
}

TEST(SampledPath, PassesThroughItsKnotsWithContinuousVelocity) {
  const SampledPath p(
      {{0, Vec3(0, 0, 0)}, {2, Vec3(1, 0, 0.2)}, {4, Vec3(1, 1, 0.4)}, {7, Vec3(0, 2, 0.4)}});
  EXPECT_LT((p.at(2).pose - Vec3(1, 0, 0.2)).norm(), 1e-12);
  EXPECT_LT((p.at(4).pose - Vec3(1, 1, 0.4)).norm(), 1e-12);
  for (double t : {2.0, 4.0}) {
    EXPECT_LT((p.at(t - 1e-7).velocity - p.at(t + 1e-7).velocity).norm(), 1e-5);
  }
  EXPECT_EQ(p.at(0).velocity, Vec3::Zero());
  EXPECT_EQ(p.at(8).velocity, Vec3::Zero());
  expectDerivativesConsistent(p, 0.1, 1.9);
}

TEST(SampledPath, PolylineTimesFollowTheWalkingSpeed) {
  auto p = SampledPath::polyline({Vec3(0, 0, 0), Vec3(3, 0, 0), Vec3(3, 4, 0)}, 0.5);
  EXPECT_DOUBLE_EQ(p->duration(), 14.0);
  EXPECT_THROW(SampledPath::polyline({Vec3(0, 0, 0), Vec3(0, 0, 1)}, 0.5), std::invalid_argument);
}

TEST(SampledPath, RejectsBadKnots) {
  EXPECT_THROW(SampledPath({{0, Vec3::Zero()}}), std::invalid_argument);
  EXPECT_THROW(SampledPath({{0, Vec3::Zero()}, {0, Vec3::Ones()}}), std::invalid_argument);
  EXPECT_THROW(SampledPath({{0, Vec3::Zero()}, {1, Vec3(std::nan(""), 0, 0)}}),
               std::invalid_argument);
}

}  // namespace
}  // namespace walker::path
