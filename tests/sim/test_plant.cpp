// Simulated plant: RK4 accuracy, drive limits, friction, non-finite states.
#include "walker/sim/plant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace walker::sim {
namespace {

PlantParams frictionless() {
  PlantParams p;
  p.friction_ns_per_m = 0.0;
  p.force_limit_n = 1e6;
  p.force_rate_limit_nps = 1e9;
  return p;
}

PlantState run(PlantParams params, const Vec4& force, double dt, double duration) {
  PlantState s{Vec3(0, 0, 0.3), Vec3(0.2, -0.1, 1.5), force};
  Plant plant(params, s);
  const int n = static_cast<int>(std::lround(duration / dt));
  for (int i = 0; i < n; ++i)
    EXPECT_TRUE(plant.step(force, dt));
  return plant.state();
}

TEST(Plant, Rk4ErrorShrinksSixteenfoldWhenTheStepHalves) {
  // A strongly rotating walker with a COG offset: the centripetal term makes it nonlinear.
  PlantParams p = frictionless();
  p.body.cog_offset_m = 0.08;
  const Vec4 f(20, -10, 15, 5);
  const double T = 2.0;
  const PlantState ref = run(p, f, 1e-4, T);
  auto err = [&](double dt) {
    const PlantState s = run(p, f, dt, T);
    return (s.pose - ref.pose).norm() + (s.velocity - ref.velocity).norm();
  };
  const double e1 = err(0.04), e2 = err(0.02), e3 = err(0.01);
  const double r1 = e1 / e2, r2 = e2 / e3;
  RecordProperty("ratio_40_to_20ms", std::to_string(r1));
  RecordProperty("ratio_20_to_10ms", std::to_string(r2));
  EXPECT_GT(r1, 12.0);
  EXPECT_LT(r1, 20.0);
  EXPECT_GT(r2, 12.0);
  EXPECT_LT(r2, 20.0);
}

TEST(Plant, WithoutInputOrRotationTheCogVelocityStaysConstant) {
  PlantParams p = frictionless();
  PlantState s{Vec3(1, 2, 0.7), Vec3(0.3, -0.4, 0.0), Vec4::Zero()};
  Plant plant(p, s);
  for (int i = 0; i < 20000; ++i)
    ASSERT_TRUE(plant.step(Vec4::Zero(), 5e-4));
  const Vec3 v0 = plant.model().K(0.7) * s.velocity;
  const Vec3 v1 = plant.model().K(plant.state().pose.z()) * plant.state().velocity;
  EXPECT_LT((v1 - v0).norm(), 1e-12);
  EXPECT_NEAR(plant.state().pose.x(), 1 + 0.3 * 10, 1e-9);
}

TEST(Plant, DrivesSaturateAndSlewAtTheirLimits) {
  PlantParams p;
  p.force_limit_n = 60;
  p.force_rate_limit_nps = 600;
  Plant plant(p, PlantState{});
  ASSERT_TRUE(plant.step(Vec4(500, -500, 10, 0), 0.01));
  EXPECT_NEAR(plant.state().force[0], 6.0, 1e-12);  // 600 N/s × 10 ms
  EXPECT_NEAR(plant.state().force[1], -6.0, 1e-12);
  EXPECT_NEAR(plant.state().force[2], 6.0, 1e-12);
  for (int i = 0; i < 100; ++i)
    ASSERT_TRUE(plant.step(Vec4(500, -500, 10, 0), 0.01));
  EXPECT_DOUBLE_EQ(plant.state().force[0], 60.0);
  EXPECT_DOUBLE_EQ(plant.state().force[1], -60.0);
  EXPECT_DOUBLE_EQ(plant.state().force[2], 10.0);
}

TEST(Plant, ViscousFrictionBringsACoastingWalkerToRest) {
  PlantParams p;
  p.friction_ns_per_m = 5.0;
  Plant plant(p, PlantState{Vec3::Zero(), Vec3(0.5, 0.2, 0.3), Vec4::Zero()});
  double last = plant.state().velocity.norm();
  for (int k = 0; k < 60; ++k) {
    for (int i = 0; i < 2000; ++i)
      ASSERT_TRUE(plant.step(Vec4::Zero(), 5e-4));
    const double now = plant.state().velocity.norm();
    EXPECT_LT(now, last);
    last = now;
  }
  EXPECT_LT(last, 0.05);
}

TEST(Plant, RefusesANonFiniteStepAndKeepsItsState) {
  Plant plant(PlantParams{}, PlantState{});
  Vec4 bad = Vec4::Zero();
  bad[2] = std::numeric_limits<double>::quiet_NaN();
  const PlantState before = plant.state();
  EXPECT_FALSE(plant.step(bad, 0.001));
  EXPECT_EQ(plant.state().pose, before.pose);
  EXPECT_EQ(plant.state().velocity, before.velocity);
}

}  // namespace
}  // namespace walker::sim
