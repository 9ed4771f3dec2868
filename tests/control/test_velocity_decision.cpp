// Velocity decision (paper 001 §2, eq. 3–6): states, reward, SARSA update, ε-greedy, limits.
#include "walker/control/velocity_decision.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "alloc_counter.hpp"

namespace walker::control {
namespace {

constexpr double kTau = 0.02;

VelocityDecisionParams greedyOnly() {
  VelocityDecisionParams p;
  p.greedy_probability = 1.0;  // deterministic: always the largest Q
  p.follow_prescription = false;
  return p;
}

/// Q-tables that prefer `a` in state `s` on every axis.
AxisQTables preferring(SpeedState s, SpeedAction a, double q) {
  AxisQTables t{};
  for (auto& table : t)
    table[static_cast<int>(s)][static_cast<int>(a)] = q;
  return t;
}

TEST(SpeedState, BandEdgesBelongToTheMatchedState) {  // eq. 3 with |v − V| ≤ τ
  EXPECT_EQ(classifySpeed(0.5 - kTau, 0.5, kTau), SpeedState::kMatched);
  EXPECT_EQ(classifySpeed(0.5 + kTau, 0.5, kTau), SpeedState::kMatched);
  EXPECT_EQ(classifySpeed(0.5 - kTau - 1e-9, 0.5, kTau), SpeedState::kSlower);
  EXPECT_EQ(classifySpeed(0.5 + kTau + 1e-9, 0.5, kTau), SpeedState::kFaster);
}

TEST(SpeedReward, IsEquationFive) {
  // binary fractions, so that |ΔV| = τ is exact
  EXPECT_EQ(speedReward(0.5, 0.5, 0.25), 100.0);
  EXPECT_EQ(speedReward(0.75, 0.5, 0.25), 100.0);
  EXPECT_EQ(speedReward(0.25, 0.5, 0.25), 100.0);
  EXPECT_EQ(speedReward(0.875, 0.5, 0.25), -1000.0 * 0.375);
  EXPECT_NEAR(speedReward(0.55, 0.5, kTau), -1000.0 * 0.05, 1e-9);
  EXPECT_NEAR(speedReward(0.2, 0.5, kTau), -1000.0 * 0.3, 1e-9);
}

TEST(VelocityDecision, SarsaUpdateIsEquationSix) {
  VelocityDecision d(greedyOnly(), 1);
  ASSERT_TRUE(d.setQ(preferring(SpeedState::kSlower, SpeedAction::kSpeedUp, 10.0)));
  d.restart(Vec3::Zero());
  const Vec3 patient = Vec3::Constant(0.05);
  EXPECT_NEAR(d.decide(patient).x(), 0.01, 1e-15);  // s₁, greedy a₁: v += Δv, no reward yet
  EXPECT_EQ(d.q()[0][0][0], 10.0);
  // v = 0.01, V = 0.05: still s₁, R = −1000 × 0.04; A′ = a₁ (Q 10 is the largest), so
  // Q(s₁, a₁) += α [R + γ Q(s₁, a₁) − Q(s₁, a₁)].
  d.decide(patient);
  const double expected = 10.0 + 0.55 * (-40.0 + 0.85 * 10.0 - 10.0);
  EXPECT_NEAR(d.q()[0][0][0], expected, 1e-12);
  EXPECT_NEAR(d.velocity().x(), 0.02, 1e-15);
}

TEST(VelocityDecision, MatchedStateEndsTheEpisodeAndHoldsTheSetPoint) {  // paper step 4
  VelocityDecision d(greedyOnly(), 1);
  ASSERT_TRUE(d.setQ(preferring(SpeedState::kSlower, SpeedAction::kSpeedUp, 10.0)));
  d.restart(Vec3::Zero());
  d.decide(Vec3::Constant(0.03));                 // s₁ → a₁, v = 0.01
  const Vec3 v = d.decide(Vec3::Constant(0.03));  // |0.01 − 0.03| ≤ τ: s₂, terminal
  EXPECT_NEAR(v.x(), 0.01, 1e-15);                // held, not explored
  // Terminal update: no successor, Q(s₁, a₁) += α [100 − Q(s₁, a₁)].
  EXPECT_NEAR(d.q()[0][0][0], 10.0 + 0.55 * (100.0 - 10.0), 1e-12);
  for (int i = 0; i < 1000; ++i)
    EXPECT_NEAR(d.decide(Vec3::Constant(0.03)).x(), 0.01, 1e-15);
  EXPECT_EQ(d.explorations(), 0u);
}

TEST(VelocityDecision, WithoutHoldTheMatchedStateKeepsExploring) {
  VelocityDecisionParams p;
  p.hold_when_matched = false;
  p.follow_prescription = false;
  VelocityDecision d(p, 3);
  d.restart(Vec3::Constant(0.5));
  for (int i = 0; i < 3000; ++i)
    d.decide(Vec3::Constant(0.5));
  // a third of the decisions explore, on three axes
  EXPECT_NEAR(static_cast<double>(d.explorations()) / 9000.0, 0.33, 0.03);
}

TEST(VelocityDecision, GreedyActionIsTakenWithProbabilityEpsilonPlusItsRandomShare) {
  VelocityDecisionParams p;
  p.learning_rate = 1e-12;  // Q frozen in practice: the policy stays "speed up in s₁"
  p.follow_prescription = false;
  p.limit = Vec3::Constant(1e6);
  VelocityDecision d(p, 7);
  ASSERT_TRUE(d.setQ(preferring(SpeedState::kSlower, SpeedAction::kSpeedUp, 1e9)));
  d.restart(Vec3::Zero());
  const int n = 20000;
  for (int i = 0; i < n; ++i)
    d.decide(Vec3::Constant(1e5));  // always s₁
  const double explored = static_cast<double>(d.explorations()) / (3.0 * n);
  EXPECT_NEAR(explored, 1.0 - 0.67, 0.01);
  // E[Δv] per decision = Δv (P(a₁) − P(a₃)) = Δv ((0.67 + 0.33/3) − 0.33/3) = 0.67 Δv.
  EXPECT_NEAR(d.velocity().x() / (n * 0.01), 0.67, 0.02);
}

TEST(VelocityDecision, LearnsToFollowAPatientWhoAcceleratesGently) {
  VelocityDecisionParams p;
  p.follow_prescription = false;  // plain eq. 4, learning from empty Q-tables
  VelocityDecision d(p, 11);
  d.restart(Vec3::Zero());
  int in_step = 0;
  const int n = 2000;  // 20 s at 100 Hz, the patient ramps 0 → 0.6 m/s at 0.1 m/s²
  for (int i = 0; i < n; ++i) {
    const double big_v = std::min(0.6, 0.001 * i);
    const Vec3 v = d.decide(Vec3(big_v, 0.5 * big_v, 0.0));
    in_step += (std::abs(v.x() - big_v) <= kTau && std::abs(v.y() - 0.5 * big_v) <= kTau) ? 1 : 0;
  }
  EXPECT_GT(static_cast<double>(in_step) / n, 0.9);
  // and what it learned is the obvious policy: speed up when slower, slow down when faster
  for (int axis = 0; axis < 2; ++axis) {
    const auto& slower = d.q()[axis][0];
    EXPECT_GT(slower[0], slower[1]) << axis;
    EXPECT_GT(slower[0], slower[2]) << axis;
  }
}

TEST(VelocityDecision, FollowsThePrescriptionAndDecidesOnlyTheDeparture) {
  VelocityDecision d(VelocityDecisionParams{}, 5);  // follow_prescription on (default)
  d.restart(Vec3::Zero());
  double prescribed = 0.0;
  int in_step = 0;
  for (int i = 0; i < 1000; ++i) {
    const double next = 1.0 - std::exp(-0.5 * 0.01 * (i + 1));  // the paper's ẋ_d
    const Vec3 v = d.decide(Vec3::Constant(0.9 * prescribed), Vec3::Constant(next - prescribed));
    prescribed = next;
    in_step += std::abs(v.x() - 0.9 * prescribed) <= kTau + 0.01 ? 1 : 0;
  }
  EXPECT_GT(in_step, 900);  // the patient walks 10 % slower than prescribed; the walker too
}

TEST(VelocityDecision, IsReproducibleFromItsSeed) {
  VelocityDecision a(VelocityDecisionParams{}, 42), b(VelocityDecisionParams{}, 42),
      c(VelocityDecisionParams{}, 43);
  bool differs = false;
  for (int i = 0; i < 500; ++i) {
    const Vec3 patient(std::sin(0.01 * i), 0.3, -0.1);
    const Vec3 va = a.decide(patient);
    EXPECT_EQ(va, b.decide(patient));
    differs = differs || va != c.decide(patient);
  }
  EXPECT_TRUE(differs);
}

TEST(VelocityDecision, NonFiniteInputChangesNothing) {
  VelocityDecision d(VelocityDecisionParams{}, 1);
  d.restart(Vec3::Constant(0.2));
  d.decide(Vec3::Constant(0.5));
  const AxisQTables q = d.q();
  const Vec3 v = d.velocity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(d.decide(Vec3(nan, 0.5, 0.5)), v);
  EXPECT_EQ(d.decide(Vec3::Constant(0.5), Vec3(0, INFINITY, 0)), v);
  EXPECT_EQ(d.q(), q);
  AxisQTables bad = q;
  bad[1][2][0] = nan;
  EXPECT_FALSE(d.setQ(bad));
  EXPECT_EQ(d.q(), q);
}

TEST(VelocityDecision, SetPointNeverExceedsItsLimitWhateverTheSensorSays) {
  VelocityDecision d(VelocityDecisionParams{}, 1);
  d.restart(Vec3(100.0, -100.0, 0.0));  // clamped at once
  EXPECT_LE(d.velocity().cwiseAbs().maxCoeff(), 1.5);
  for (int i = 0; i < 5000; ++i) {
    const Vec3 v = d.decide(Vec3(1e6, -1e6, 1e6));
    ASSERT_LE(std::abs(v.x()), 1.5);
    ASSERT_LE(std::abs(v.y()), 1.5);
    ASSERT_LE(std::abs(v.z()), 1.0);
  }
}

TEST(VelocityDecision, DecideAllocatesNothing) {
  VelocityDecision d(VelocityDecisionParams{}, 1);
  d.restart(Vec3::Zero());
  walker::test::AllocationCounter count;
  for (int i = 0; i < 1000; ++i)
    d.decide(Vec3(0.001 * i, 0.5, 0.0), Vec3::Constant(1e-4));
  EXPECT_EQ(count.count(), 0u);
}

TEST(VelocityDecisionParams, InvalidValuesAreNamed) {
  VelocityDecisionParams p;
  p.learning_rate = 0.0;
  EXPECT_NE(p.validate().find("learning_rate"), std::string::npos);
  p = {};
  p.greedy_probability = 1.5;
  EXPECT_NE(p.validate().find("greedy_probability"), std::string::npos);
  p = {};
  p.tolerance.y() = -0.02;
  EXPECT_NE(p.validate().find("tolerance"), std::string::npos);
  p = {};
  p.step.z() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(p.validate().find("step"), std::string::npos);
  EXPECT_THROW(VelocityDecision(p, 1), std::invalid_argument);
}

}  // namespace
}  // namespace walker::control
