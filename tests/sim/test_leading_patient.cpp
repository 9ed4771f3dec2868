// The leading patient of active training: he walks the path by himself and the IR sensor
// measures him; the walker's distance neither tilts nor fells him. (Following is unchanged:
// tests/sim/test_patient.cpp.)
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "walker/path/training_path.hpp"
#include "walker/sim/patient.hpp"
#include "walker/sim/simulated_walker.hpp"

namespace walker::sim {
namespace {

constexpr double kDt = 5e-4;
const path::TrainingPath kPath(Vec2(2.0, 2.0), Vec2(1.0, 1.0), 0.5, std::numbers::pi / 4);

PatientParams leading(double pace = 1.0) {
  PatientParams p;
  p.leading = true;
  p.lead_pace = pace;
  p.max_speed_mps = 2.0;
  return p;
}

/// Steps a leading patient for `seconds` with the walker standing at `walker`.
double walk(Patient& patient, double seconds, const Vec3& walker) {
  double t = 0.0;
  const int n = static_cast<int>(std::lround(seconds / kDt));
  for (int i = 0; i < n; ++i) {
    t += kDt;
    patient.step(t, kDt, walker, Vec3::Zero());
  }
  return t;
}

TEST(LeadingPatient, StartsAtThePathsStartAndWalksIt) {
  Patient patient(leading(), {}, Vec3(3.0, 4.0, 0.9), Vec3::Zero(), &kPath);
  EXPECT_NEAR((patient.state().mean_position - Vec2(2.0, 2.0)).norm(), 0.0, 1e-12);
  const double t = walk(patient, 15.0, Vec3(3.0, 4.0, 0.9));
  const path::PathSample d = kPath.at(t);
  EXPECT_LT((patient.state().mean_position - d.pose.head<2>()).norm(), 0.05);
  EXPECT_LT((patient.walkingVelocity().head<2>() - d.velocity.head<2>()).norm(), 0.02);
  EXPECT_NEAR(patient.state().yaw, std::numbers::pi / 4, 0.02);  // faces the way he walks
}

TEST(LeadingPatient, WalksAtHisOwnPace) {
  Patient patient(leading(0.8), {}, Vec3::Zero(), Vec3::Zero(), &kPath);
  const double t = walk(patient, 15.0, Vec3::Zero());
  // 20 % slower than prescribed: where the path was at 0.8 t.
  EXPECT_LT((patient.state().mean_position - kPath.at(0.8 * t).pose.head<2>()).norm(), 0.05);
  EXPECT_NEAR(patient.walkingVelocity().x(), 0.8 * kPath.at(0.8 * t).velocity.x(), 0.02);
}

TEST(LeadingPatient, DoesNotFallWhenTheWalkerIsFarAway) {
  Patient patient(leading(), {}, Vec3::Zero(), Vec3::Zero(), &kPath);
  walk(patient, 20.0, Vec3(-10.0, -10.0, 0.0));          // 25 m behind him, for 20 s
  EXPECT_GT(patient.state().displacement.norm(), 20.0);  // reported …
  EXPECT_FALSE(patient.fall().fell);                     // … but not a fall
  EXPECT_EQ(patient.state().phase, PatientState::Phase::kWalking);
}

TEST(LeadingPatient, NeedsAPath) {
  EXPECT_THROW(Patient(leading(), {}, Vec3::Zero(), Vec3::Zero(), nullptr), std::invalid_argument);
  SimParams p;
  p.patient = leading();
  EXPECT_THROW(SimulatedWalker{p}, std::invalid_argument);
}

TEST(LeadingPatient, IrSensorMeasuresHisTrunkWithTheGait) {
  SimParams p;
  p.patient = leading();
  p.initial.pose = Vec3(3.0, 4.0, 0.9);
  p.initial.velocity = Vec3::Zero();
  SimulatedWalker w(p, &kPath);
  w.advanceTo(10'000'000'000LL);  // 10 s, walker standing still (no command)
  // Over a few strides, the IR mean is the walking velocity; single samples swing with the gait.
  Vec3 sum = Vec3::Zero();
  double swing = 0.0;
  int n = 0;
  for (int i = 0; i < 300; ++i) {
    w.advanceTo(w.nowNs() + 10'000'000);
    msg::PatientSpeedSample s;
    ASSERT_TRUE(w.takePatientSpeed(s));
    sum += s.velocity;
    swing = std::max(swing, std::abs(s.velocity.x() - w.patient().walkingVelocity().x()));
    ++n;
  }
  const Vec3 mean = sum / n;
  EXPECT_NEAR(mean.x(), w.patient().walkingVelocity().x(), 0.02);
  EXPECT_NEAR(mean.y(), w.patient().walkingVelocity().y(), 0.02);
  EXPECT_GT(swing, 0.08);  // the trunk surges with every step: why the decision is filtered
  EXPECT_FALSE(w.patient().fall().fell);
}

TEST(LeadingPatient, RefusesANonPositivePace) {
  PatientParams p = leading(0.0);
  EXPECT_NE(p.validate().find("lead_pace"), std::string::npos);
}

}  // namespace
}  // namespace walker::sim
