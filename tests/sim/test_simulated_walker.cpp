// Simulated walker: virtual clock, sensor rates, reproducibility, fault stops.
#include "walker/sim/simulated_walker.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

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

}  // namespace
}  // namespace walker::sim
