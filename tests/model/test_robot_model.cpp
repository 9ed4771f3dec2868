// Robot model (SPEC §3; paper 000 eq. 11, 19–26): Jacobians, pseudo-inverse, special cases.
#include "walker/model/robot_model.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "walker/util/rng.hpp"

namespace walker::model {
namespace {

RobotModel offsetModel(double r0, double beta) {
  RobotParams p;
  p.cog_offset_m = r0;
  p.cog_direction_rad = beta;
  return RobotModel(p);
}

Vec3 randomVec3(util::Rng& rng, double scale) {
  return {rng.uniform(-scale, scale), rng.uniform(-scale, scale), rng.uniform(-scale, scale)};
}

double relErr(double a, double b) {
  return std::abs(a - b) / std::max(1.0, std::abs(b));
}

TEST(RobotModel, JacobiansMatchCentralFiniteDifferencesOnRandomStates) {
  util::Rng rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const RobotModel m = offsetModel(rng.uniform(0.0, 0.1), rng.uniform(-3.0, 3.0));
    const Vec3 xi = randomVec3(rng, 2.0);
    const Vec4 u(rng.uniform(-60, 60), rng.uniform(-60, 60), rng.uniform(-60, 60),
                 rng.uniform(-60, 60));
    const double theta = rng.uniform(-7.0, 7.0);
    const Mat3 a = m.jacobianXi(xi, theta);
    const Mat34 b = m.jacobianU(theta);
    const double h = 1e-6;
    for (int j = 0; j < 3; ++j) {
      Vec3 dp = xi, dm = xi;
      dp[j] += h;
      dm[j] -= h;
      const Vec3 fd = (m.acceleration(dp, u, theta) - m.acceleration(dm, u, theta)) / (2 * h);
      for (int i = 0; i < 3; ++i)
        EXPECT_LT(relErr(a(i, j), fd[i]), 1e-6) << i << "," << j;
    }
    for (int j = 0; j < 4; ++j) {
      Vec4 up = u, um = u;
      up[j] += h;
      um[j] -= h;
      const Vec3 fd = (m.acceleration(xi, up, theta) - m.acceleration(xi, um, theta)) / (2 * h);
      for (int i = 0; i < 3; ++i)
        EXPECT_LT(relErr(b(i, j), fd[i]), 1e-6) << i << "," << j;
    }
  }
}

TEST(RobotModel, ExactJacobianIsTwiceThePapersHalfTerm) {
  // Paper eq. 24 writes −ṗ = qθ̇ and −q̇ = −pθ̇; the exact ∂c/∂θ̇ is twice that (SPEC §6).
  const RobotModel m = offsetModel(0.05, 0.3);
  const double theta = 0.7;
  const Vec3 xi(0.1, -0.2, 0.4);
  const Mat3 a = m.jacobianXi(xi, theta);
  EXPECT_NEAR(a(0, 2), 2.0 * m.q(theta) * xi.z(), 1e-15);
  EXPECT_NEAR(a(1, 2), -2.0 * m.p(theta) * xi.z(), 1e-15);
  EXPECT_EQ(a.col(0).norm() + a.col(1).norm() + a.row(2).norm(), 0.0);
}

TEST(RobotModel, BTimesPseudoInverseIsIdentity) {
  util::Rng rng(3);
  for (int trial = 0; trial < 100; ++trial) {
    const RobotModel m = offsetModel(rng.uniform(0.0, 0.3), rng.uniform(-3.0, 3.0));
    const double theta = rng.uniform(-10.0, 10.0);
    const Mat3 i = m.B(theta) * m.Bpinv(theta);
    EXPECT_LT((i - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(RobotModel, RimSpeedsAndWheelOdometryAreEachOthersInverse) {
  util::Rng rng(11);
  for (int trial = 0; trial < 100; ++trial) {
    const RobotModel m = offsetModel(rng.uniform(0.0, 0.1), rng.uniform(-3.0, 3.0));
    const Vec3 xi = randomVec3(rng, 1.0);
    const double theta = rng.uniform(-7.0, 7.0);
    const Vec4 rim = m.rimSpeeds(xi, theta);
    EXPECT_NEAR((rim - m.B(theta).transpose() * (m.K(theta) * xi)).norm(), 0.0, 1e-12);
    EXPECT_NEAR((m.velocityFromRimSpeeds(rim, theta) - xi).norm(), 0.0, 1e-12) << trial;
  }
  // Pure translation along x at θ = 0: wheels 2 and 4 roll at vx, 1 and 3 stand.
  const Vec4 rim = offsetModel(0.0, 0.0).rimSpeeds(Vec3(0.3, 0.0, 0.0), 0.0);
  EXPECT_NEAR((rim - Vec4(0.0, 0.3, 0.0, 0.3)).norm(), 0.0, 1e-15);
}

TEST(RobotModel, ZeroCogOffsetGivesIdentityKAndZeroPQ) {
  const RobotModel m = offsetModel(0.0, 1.0);
  for (double theta : {0.0, 0.4, 2.0, -3.0}) {
    EXPECT_EQ(m.p(theta), 0.0);
    EXPECT_EQ(m.q(theta), 0.0);
    EXPECT_EQ(m.K(theta), Mat3::Identity());
    EXPECT_EQ(m.centripetal(Vec3(1, 2, 3), theta), Vec3::Zero());
  }
  const Vec4& lambda = m.momentArms();
  for (int i = 0; i < 4; ++i)
    EXPECT_DOUBLE_EQ(lambda[i], 0.4);
}

TEST(RobotModel, PAndQMatchThePapersMomentArmForm) {
  // Paper 000 §2.1: p = ½[sinθ(λ₁−λ₃) + cosθ(λ₂−λ₄)], q = ½[sinθ(λ₂−λ₄) − cosθ(λ₁−λ₃)].
  const RobotModel m = offsetModel(0.06, 1.1);
  const Vec4& l = m.momentArms();
  for (double theta : {0.0, 0.5, 1.7, -2.2}) {
    const double s = std::sin(theta), c = std::cos(theta);
    EXPECT_NEAR(m.p(theta), 0.5 * (s * (l[0] - l[2]) + c * (l[1] - l[3])), 1e-15);
    EXPECT_NEAR(m.q(theta), 0.5 * (s * (l[1] - l[3]) - c * (l[0] - l[2])), 1e-15);
  }
}

TEST(RobotModel, NoInputAndNoRotationLeavesCogVelocityConstant) {
  const RobotModel m = offsetModel(0.04, std::numbers::pi / 4);
  for (double theta : {0.0, 1.0, -2.5}) {
    const Vec3 xi(0.3, -0.2, 0.0);
    EXPECT_EQ(m.acceleration(xi, Vec4::Zero(), theta), Vec3::Zero());
  }
}

TEST(RobotModel, ReferenceInputRealisesTheReferenceAcceleration) {
  util::Rng rng(11);
  const RobotModel m = offsetModel(0.04, 0.8);
  for (int trial = 0; trial < 100; ++trial) {
    const Vec3 xi_r = randomVec3(rng, 1.0);
    const Vec3 acc = randomVec3(rng, 0.5);
    const double theta = rng.uniform(-4.0, 4.0);
    const Vec4 u = m.referenceInput(xi_r, acc, theta);
    EXPECT_LT((m.acceleration(xi_r, u, theta) - acc).norm(), 1e-12);
    // Minimum norm: u lies in the row space of B, i.e. u = Bᵀ w.
    const Vec4 proj =
        m.B(theta).transpose() * (m.B(theta) * m.B(theta).transpose()).inverse() * m.B(theta) * u;
    EXPECT_LT((proj - u).norm(), 1e-9);
  }
}

TEST(RobotModel, DiscretisationIsForwardEuler) {
  const RobotModel m = offsetModel(0.04, 0.3);
  const Vec3 xi(0.2, 0.1, 0.5);
  const double theta = 0.9, T = 0.01;
  const DiscreteErrorModel d = m.discretise(xi, theta, T);
  EXPECT_LT((d.A - (Mat3::Identity() + T * m.jacobianXi(xi, theta))).norm(), 1e-15);
  EXPECT_LT((d.B - T * m.jacobianU(theta)).norm(), 1e-15);
}

TEST(RobotModel, MassMatrixIncludesPatientInertiaAtTheCog) {
  RobotParams p;
  const RobotModel m(p);
  EXPECT_DOUBLE_EQ(m.massMatrix()(0, 0), 118.0);
  EXPECT_DOUBLE_EQ(m.massMatrix()(2, 2), 27.7 + 60.0 * 0.04 * 0.04);
}

TEST(RobotModel, RejectsNonPhysicalParametersNamingTheField) {
  auto message = [](RobotParams p) {
    try {
      RobotModel m(p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  RobotParams p;
  p.robot_mass_kg = -3;
  EXPECT_NE(message(p).find("robot_mass_kg"), std::string::npos);
  p = {};
  p.wheel_distance_m = 0;
  EXPECT_NE(message(p).find("wheel_distance_m"), std::string::npos);
  p = {};
  p.inertia_kgm2 = std::nan("");
  EXPECT_NE(message(p).find("inertia_kgm2"), std::string::npos);
  p = {};
  p.cog_offset_m = 0.5;  // outside the wheel base
  EXPECT_NE(message(p).find("cog_offset_m"), std::string::npos);
}

}  // namespace
}  // namespace walker::model
