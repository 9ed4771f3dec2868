// Patient model: following the walker, gait, chest-IMU physics, falling.
#include "walker/sim/patient.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "walker/sim/sensors.hpp"

namespace walker::sim {
namespace {

constexpr double kDt = 5e-4;
constexpr double kG = 9.80665;

/// Drives a patient behind a walker that moves kinematically (no plant) along +x at `speed`.
struct Rig {
  explicit Rig(const PatientParams& p = {}, const IncoordinationEvent& e = {}, double speed = 0.3)
      : speed_(speed), patient(p, e, Vec3::Zero(), Vec3(speed, 0, 0)) {}
  void run(double seconds) {
    const int n = static_cast<int>(std::lround(seconds / kDt));
    for (int i = 0; i < n; ++i) {
      t += kDt;
      pose.x() += speed_ * kDt;
      patient.step(t, kDt, pose, Vec3(speed_, 0, 0));
      max_disp = std::max(max_disp, patient.state().displacement.norm());
    }
  }
  double speed_;
  Patient patient;
  Vec3 pose = Vec3::Zero();
  double t = 0.0;
  double max_disp = 0.0;
};

/// Dominant frequency of a signal by a direct DFT scan over [lo, hi] Hz.
double dominantFrequency(const std::vector<double>& x, double rate, double lo, double hi) {
  double mean = 0;
  for (double v : x)
    mean += v;
  mean /= static_cast<double>(x.size());
  double best = 0, best_f = 0;
  for (double f = lo; f <= hi; f += 0.01) {
    double re = 0, im = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double a = 2 * std::numbers::pi * f * static_cast<double>(i) / rate;
      re += (x[i] - mean) * std::cos(a);
      im += (x[i] - mean) * std::sin(a);
    }
    if (re * re + im * im > best) {
      best = re * re + im * im;
      best_f = f;
    }
  }
  return best_f;
}

TEST(Patient, KeepsUpWithAWalkerAtAComfortablePace) {
  Rig rig;
  rig.run(30.0);
  EXPECT_FALSE(rig.patient.fall().fell);
  EXPECT_LT(rig.max_disp, 0.1);
  EXPECT_EQ(rig.patient.state().phase, PatientState::Phase::kWalking);
}

TEST(Patient, VerticalChestAccelerationOscillatesAtTheStepFrequency) {
  PatientParams p;
  p.gait.step_frequency_hz = 1.9;
  Rig rig(p);
  rig.run(5.0);  // settle
  std::vector<double> az, ay_lateral;
  for (int i = 0; i < 8 * 200; ++i) {
    rig.run(0.005);
    az.push_back(rig.patient.state().trunk_acceleration.z());
    ay_lateral.push_back(rig.patient.state().trunk_position.y());
  }
  EXPECT_NEAR(dominantFrequency(az, 200.0, 0.5, 4.0), 1.9, 0.05);
  // Mediolateral sway repeats once per stride: half the step frequency.
  EXPECT_NEAR(dominantFrequency(ay_lateral, 200.0, 0.3, 4.0), 0.95, 0.05);
}

TEST(Patient, ChestImuAtRestSeesOnlyGravityTiltedByTheLean) {
  PatientParams p;
  p.lean_rad = 0.1;
  Patient patient(p, {}, Vec3::Zero(), Vec3::Zero());
  for (int i = 0; i < 2000; ++i)
    patient.step(i * kDt, kDt, Vec3::Zero(), Vec3::Zero());
  ImuNoiseParams quiet;
  quiet.accel_density_mps2 = quiet.gyro_density_rps = 0;
  quiet.accel_bias_sigma_mps2 = quiet.gyro_bias_sigma_rps = quiet.angle_noise_rad = 0;
  ImuModel imu(quiet, util::Rng(1));
  const msg::ImuSample s = imu.sample(0, patient.state());
  EXPECT_NEAR(s.accel_mps2.norm(), kG, 1e-9);
  // Leaning forward by 0.1 rad dips the sensor's x axis: the reaction to gravity (straight up)
  // then has a component along −x, and most of it stays on +z.
  EXPECT_NEAR(s.accel_mps2.x(), -kG * std::sin(0.1), 1e-6);
  EXPECT_NEAR(s.accel_mps2.z(), kG * std::cos(0.1), 1e-6);
  EXPECT_NEAR(s.angle_rad.y(), 0.1, 1e-9);  // pitch
  EXPECT_LT(s.gyro_rps.norm(), 1e-9);
}

TEST(Patient, GyroIntegratesToTheTrunkYawWhenTheWalkerTurns) {
  PatientParams p;
  Patient patient(p, {}, Vec3::Zero(), Vec3::Zero());
  const double rate = 0.2;
  Vec3 pose = Vec3::Zero();
  double t = 0, integral = 0;
  for (int i = 0; i < 20000; ++i) {
    t += kDt;
    pose.z() += rate * kDt;
    patient.step(t, kDt, pose, Vec3(0, 0, rate));
    if (i >= 4000) integral += patient.state().trunk_rate_body.z() * kDt;  // after settling
  }
  EXPECT_NEAR(integral, rate * 8.0, 0.02);
}

TEST(Patient, FallsForwardWhenItsLegsCannotKeepUpWithTheWalker) {
  IncoordinationEvent e;
  e.kind = IncoordinationKind::kFatigue;
  e.onset_s = 5.0;
  e.fraction = 0.4;
  e.ramp_s = 1.0;
  Rig rig({}, e, 0.45);
  double max_acc = 0, max_tilt = 0;
  for (int i = 0; i < 20000; ++i) {
    rig.run(kDt);
    const PatientState& s = rig.patient.state();
    const Vec3 specific = s.trunk_acceleration + Vec3(0, 0, kG);
    max_acc = std::max(max_acc, specific.norm());
    max_tilt = std::max(max_tilt, std::acos(std::clamp(s.trunk_rotation(2, 2), -1.0, 1.0)));
  }
  const FallRecord& f = rig.patient.fall();
  ASSERT_TRUE(f.fell);
  EXPECT_GT(f.onset_s, 5.0);
  EXPECT_GT(f.impact_s, f.onset_s);
  EXPECT_LT(f.impact_s - f.onset_s, 2.0);
  EXPECT_EQ(rig.patient.state().phase, PatientState::Phase::kFallen);
  EXPECT_GE(max_tilt, PatientParams{}.impact_angle_rad - 1e-6);  // the trunk pitched over
  EXPECT_GT(max_acc, 3.0 * kG);                                  // the impact's |acc| peak
  // It fell towards the walker, which is ahead along +x.
  EXPECT_GT(rig.patient.state().trunk_rotation(0, 2), 0.9);
}

TEST(Patient, DoesNotFallWhileItCanStillRecover) {
  IncoordinationEvent e;
  e.kind = IncoordinationKind::kFatigue;
  e.onset_s = 5.0;
  e.fraction = 0.4;
  e.ramp_s = 1.0;
  PatientParams p;
  p.recovery_time_s = 1e6;  // a patient who never loses balance, however far behind
  Rig rig(p, e, 0.45);
  rig.run(20.0);
  EXPECT_FALSE(rig.patient.fall().fell);
  EXPECT_GT(rig.max_disp, 1.0);
}

TEST(Patient, FallsOnlyWhenOutsideTheSupportRadiusForLongerThanTheRecoveryTime) {
  // A stumble lags the patient past a small support radius for a while, then it catches up.
  IncoordinationEvent e;
  e.kind = IncoordinationKind::kStumble;
  e.onset_s = 5.0;
  e.fraction = 0.1;
  e.ramp_s = 0.3;
  e.recovery_s = 0.5;
  auto excursion = [&](double recovery_s, bool& fell) {
    PatientParams p;
    p.support_radius_m = 0.06;
    p.recovery_time_s = recovery_s;
    Rig rig(p, e, 0.3);
    double longest = 0;
    for (int i = 0; i < 40000; ++i) {
      rig.run(kDt);
      longest = std::max(longest, rig.patient.state().outside_s);
    }
    fell = rig.patient.fall().fell;
    return longest;
  };
  bool fell = true;
  const double longest = excursion(100.0, fell);  // never falls: measure the excursion
  ASSERT_FALSE(fell);
  ASSERT_GT(longest, 0.1);
  ASSERT_LT(longest, 5.0);
  excursion(longest + 0.01, fell);
  EXPECT_FALSE(fell) << "outside for " << longest << " s, recovery time just longer";
  excursion(longest - 0.01, fell);
  EXPECT_TRUE(fell) << "outside for " << longest << " s, recovery time just shorter";
}

TEST(Incoordination, DrawsWithinTheConfiguredRanges) {
  IncoordinationParams p;
  p.enabled = true;
  util::Rng rng(5);
  int fatigue = 0, stumble = 0;
  for (int i = 0; i < 2000; ++i) {
    const IncoordinationEvent e = IncoordinationEvent::draw(p, rng);
    ASSERT_GE(e.onset_s, p.earliest_s);
    ASSERT_LE(e.onset_s, p.latest_s);
    if (e.kind == IncoordinationKind::kFatigue) {
      ++fatigue;
      ASSERT_GE(e.fraction, 0.3);
      ASSERT_LE(e.fraction, 0.6);
      ASSERT_GE(e.ramp_s, 0.5);
      ASSERT_LE(e.ramp_s, 2.0);
      EXPECT_NEAR(e.speedLimit(e.onset_s + e.ramp_s + 10, 0.5, 1.0), 0.5 * e.fraction, 1e-12);
    } else {
      ++stumble;
      EXPECT_NEAR(e.speedLimit(e.onset_s + 0.2, 0.5, 1.0), 0.5 * e.fraction, 1e-12);
      EXPECT_NEAR(e.speedLimit(e.onset_s + 100, 0.5, 1.0), 1.0, 1e-12);  // a stumble recovers
    }
    EXPECT_EQ(e.speedLimit(e.onset_s - 1e-3, 0.5, 1.0), 1.0);
  }
  EXPECT_NEAR(stumble / 2000.0, p.stumble_probability, 0.04);
  EXPECT_GT(fatigue, 0);
}

TEST(Incoordination, DisabledDrawsNoEventButConsumesTheSameRandomNumbers) {
  IncoordinationParams on, off;
  on.enabled = true;
  util::Rng a(9), b(9);
  IncoordinationEvent::draw(on, a);
  const IncoordinationEvent e = IncoordinationEvent::draw(off, b);
  EXPECT_EQ(e.kind, IncoordinationKind::kNone);
  EXPECT_EQ(a.next(), b.next());
}

TEST(Incoordination, ARecordedFallRampsTheSpeedToZeroAtTheImpact) {
  const IncoordinationEvent e = IncoordinationEvent::recorded(20.0, 20.8);
  EXPECT_STREQ(toString(e.kind), "recorded");
  EXPECT_TRUE(e.validate().empty()) << e.validate();
  EXPECT_DOUBLE_EQ(e.impactS(), 20.8);
  EXPECT_EQ(e.speedLimit(0.0, 0.5, 1.0), 1.0);  // before the onset: the legs' own limit
  EXPECT_EQ(e.speedLimit(19.999, 0.5, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(e.speedLimit(20.0, 0.5, 1.0), 0.5);     // from the onset speed …
  EXPECT_NEAR(e.speedLimit(20.4, 0.5, 1.0), 0.25, 1e-12);  // … linearly …
  EXPECT_NEAR(e.speedLimit(20.6, 0.5, 1.0), 0.125, 1e-12);
  EXPECT_EQ(e.speedLimit(20.8, 0.5, 1.0), 0.0);  // … to 0 at the impact, and after
  EXPECT_EQ(e.speedLimit(100.0, 0.5, 1.0), 0.0);
  EXPECT_EQ(e.stumblePitch(20.4), 0.0);
  EXPECT_FALSE(IncoordinationEvent::recorded(20.0, 20.0).validate().empty());
}

TEST(Incoordination, ARecordedFallStopsThePatientByTheImpact) {
  Rig rig({}, IncoordinationEvent::recorded(5.0, 5.8), 0.4);
  rig.run(4.9);
  EXPECT_GT(rig.patient.state().speed_limit_mps, 0.5);
  rig.run(0.5);
  EXPECT_LT(rig.patient.state().speed_limit_mps, 0.3);
  rig.run(0.5);
  EXPECT_EQ(rig.patient.state().speed_limit_mps, 0.0);
}

}  // namespace
}  // namespace walker::sim
