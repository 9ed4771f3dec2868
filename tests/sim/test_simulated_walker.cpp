// Simulated walker: virtual clock, sensor rates, reproducibility, fault stops.
#include "walker/sim/simulated_walker.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace walker::sim {
namespace {

TEST(SimulatedWalker, ImuArrivesAt400HzAndCameraAndIrAt100Hz) {
  SimulatedWalker w(SimParams{});
  msg::ImuSample s;
  while (w.popImu(s)) {
  }
  msg::RobotPoseSample pose;
  msg::PatientSpeedSample speed;
  w.takePose(pose);
  w.takePatientSpeed(speed);
  std::int64_t last = -1;
  int imu = 0, cam = 0, ir = 0;
  for (int k = 1; k <= 100; ++k) {
    ASSERT_TRUE(w.advanceTo(k * 10'000'000LL));
    while (w.popImu(s)) {
      if (last >= 0) {
        EXPECT_EQ(s.t_ns - last, 2'500'000);
      }
      last = s.t_ns;
      ++imu;
    }
    cam += w.takePose(pose) ? 1 : 0;
    ir += w.takePatientSpeed(speed) ? 1 : 0;
  }
  EXPECT_EQ(imu, 400);
  EXPECT_EQ(cam, 100);
  EXPECT_EQ(ir, 100);
  EXPECT_EQ(w.nowNs(), 1'000'000'000);
  EXPECT_EQ(w.imuOverruns(), 0u);
}

TEST(SimulatedWalker, UndrainedImuQueueDropsTheOldestAndCountsIt) {
  SimulatedWalker w(SimParams{});
  ASSERT_TRUE(w.advanceTo(1'000'000'000));
  EXPECT_EQ(w.imuOverruns(), 401u - 64u);
  msg::ImuSample s;
  ASSERT_TRUE(w.popImu(s));
  EXPECT_EQ(s.t_ns, 1'000'000'000 - 63 * 2'500'000);
}

TEST(SimulatedWalker, SameSeedGivesBitIdenticalSensorsAndDifferentSeedsDiffer) {
  auto trace = [](std::uint64_t seed) {
    SimParams p;
    p.seed = seed;
    p.randomize_cog = true;
    p.incoordination.enabled = true;
    SimulatedWalker w(p);
    w.command(Vec4(5, 5, -5, 5));
    std::string out;
    msg::ImuSample s;
    for (int k = 1; k <= 200; ++k) {
      w.advanceTo(k * 10'000'000LL);
      while (w.popImu(s))
        out.append(reinterpret_cast<const char*>(s.accel_mps2.data()), 24);
      msg::RobotPoseSample pose;
      if (w.takePose(pose)) out.append(reinterpret_cast<const char*>(pose.pose.data()), 24);
    }
    return out;
  };
  EXPECT_EQ(trace(42), trace(42));
  EXPECT_NE(trace(42), trace(43));
}

TEST(SimulatedWalker, RandomisedCogLiesInTheConfiguredRange) {
  for (std::uint64_t seed = 1; seed < 50; ++seed) {
    SimParams p;
    p.seed = seed;
    p.randomize_cog = true;
    SimulatedWalker w(p);
    const double r0 = w.plant().params().body.cog_offset_m;
    EXPECT_GE(r0, 0.02);
    EXPECT_LE(r0, 0.08);
    const double cadence = w.params().patient.gait.step_frequency_hz;
    EXPECT_GE(cadence, 1.8);
    EXPECT_LE(cadence, 2.0);
  }
}

TEST(SimulatedWalker, ANonFiniteCommandStopsTheRunWithAnError) {
  SimulatedWalker w(SimParams{});
  ASSERT_TRUE(w.advanceTo(10'000'000));
  w.command(Vec4(0, std::numeric_limits<double>::infinity(), 0, 0));
  EXPECT_FALSE(w.advanceTo(20'000'000));
  EXPECT_NE(w.error().find("not finite"), std::string::npos);
  const std::int64_t stopped = w.nowNs();
  w.command(Vec4::Zero());
  EXPECT_FALSE(w.advanceTo(30'000'000));  // latched: it does not silently resume
  EXPECT_EQ(w.nowNs(), stopped);
}

TEST(SimulatedWalker, RejectsSensorRatesThatDoNotDivideTheBaseRate) {
  SimParams p;
  p.sensors.imu.rate_hz = 300;
  try {
    SimulatedWalker w(p);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sensors.imu.rate_hz"), std::string::npos);
  }
}

TEST(SimulatedWalker, RejectsInvalidParametersNamingTheField) {
  SimParams p;
  p.plant.body.robot_mass_kg = -1;
  EXPECT_THROW({ SimulatedWalker w(p); }, std::invalid_argument);
  p = {};
  p.patient.support_radius_m = 0;
  try {
    SimulatedWalker w(p);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("patient.support_radius_m"), std::string::npos);
  }
}

/// A short recording: 1 s at 200 Hz, every channel a distinct ramp.
std::shared_ptr<const RecordedImuTrack> recordedRamp() {
  std::vector<msg::ImuSample> src(201);
  for (std::size_t i = 0; i < src.size(); ++i) {
    const double x = static_cast<double>(i);
    src[i].accel_mps2 = Vec3(0.01 * x, -0.02 * x, 9.8 + 0.001 * x);
    src[i].gyro_rps = Vec3(0.001 * x, 0.002 * x, -0.003 * x);
  }
  return std::make_shared<const RecordedImuTrack>(src, 200.0, Mat3::Identity(), 400.0);
}

struct Played {
  std::vector<msg::ImuSample> imu;
  std::vector<double> other;  // camera, IR, plant and patient, in order
};

Played record(const SimParams& p, double seconds) {
  SimulatedWalker w(p);
  w.command(Vec4(5, 5, -5, 5));
  Played r;
  msg::ImuSample s;
  msg::RobotPoseSample pose;
  msg::PatientSpeedSample speed;
  const auto steps = static_cast<int>(std::lround(seconds * 100));
  for (int k = 0; k <= steps; ++k) {
    EXPECT_TRUE(w.advanceTo(k * 10'000'000LL));
    while (w.popImu(s))
      r.imu.push_back(s);
    if (w.takePose(pose))
      r.other.insert(r.other.end(), {pose.pose.x(), pose.pose.y(), pose.velocity.x()});
    if (w.takePatientSpeed(speed))
      r.other.insert(r.other.end(), {speed.velocity.x(), speed.velocity.y(), speed.velocity.z()});
    r.other.insert(r.other.end(),
                   {w.plant().state().pose.x(), w.patient().state().trunk_position.x(),
                    w.patient().state().speed_limit_mps});
  }
  return r;
}

TEST(SimulatedWalker, PlaysARecordedTrackAt400HzInPlaceOfTheSyntheticImu) {
  SimParams p;
  p.seed = 7;
  p.recorded_imu = recordedRamp();
  const Played played = record(p, 1.5);
  ASSERT_EQ(played.imu.size(), 601u);  // t = 0 … 1.5 s every 2.5 ms
  for (std::size_t k = 0; k < played.imu.size(); ++k) {
    const msg::ImuSample want = p.recorded_imu->sample(static_cast<std::int64_t>(k));
    ASSERT_EQ(played.imu[k].t_ns, static_cast<std::int64_t>(k) * 2'500'000) << k;
    ASSERT_EQ(played.imu[k].accel_mps2, want.accel_mps2) << k;  // past 1 s: the last sample
    ASSERT_EQ(played.imu[k].gyro_rps, want.gyro_rps) << k;
    ASSERT_EQ(played.imu[k].angle_rad, want.angle_rad) << k;
  }
  EXPECT_NEAR(played.imu[1].accel_mps2.x(), 0.005, 1e-6);  // between the first two recorded
  EXPECT_EQ(played.imu[600].accel_mps2, played.imu[400].accel_mps2);

  // Camera, IR, plant and patient are those of the synthetic run, bit for bit; the IMU is not.
  SimParams synthetic = p;
  synthetic.recorded_imu = nullptr;
  const Played plain = record(synthetic, 1.5);
  EXPECT_EQ(played.other, plain.other);
  ASSERT_EQ(plain.imu.size(), played.imu.size());
  EXPECT_NE(plain.imu[10].accel_mps2, played.imu[10].accel_mps2);
}

TEST(SimulatedWalker, AnEventOverrideReplacesTheDrawWithoutShiftingAnyOtherStream) {
  SimParams drawn;
  drawn.seed = 11;
  drawn.incoordination.enabled = false;
  SimParams overridden = drawn;
  overridden.incoordination.enabled = true;  // drawn, then replaced: the streams do not move
  overridden.event_override = IncoordinationEvent{};
  const Played a = record(drawn, 1.0);
  const Played b = record(overridden, 1.0);
  EXPECT_EQ(a.other, b.other);
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t k = 0; k < a.imu.size(); ++k)
    ASSERT_EQ(a.imu[k].accel_mps2, b.imu[k].accel_mps2) << k;

  overridden.event_override = IncoordinationEvent::recorded(2.0, 2.8);
  SimulatedWalker w(overridden);
  EXPECT_EQ(w.patient().event().kind, IncoordinationKind::kRecorded);
  EXPECT_DOUBLE_EQ(w.patient().event().impactS(), 2.8);
}

TEST(SimulatedWalker, RejectsARecordedTrackAtAnotherRateAndABadEventOverride) {
  SimParams p;
  p.recorded_imu = recordedRamp();
  p.sensors.imu.rate_hz = 200.0;
  try {
    SimulatedWalker w(p);
    FAIL() << "accepted a 400 Hz track on a 200 Hz IMU";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("recorded_imu"), std::string::npos) << e.what();
  }
  SimParams q;
  q.event_override = IncoordinationEvent::recorded(5.0, 4.0);  // impact before the onset
  try {
    SimulatedWalker w(q);
    FAIL() << "accepted an impact before the onset";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("event_override.ramp_s"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace walker::sim
