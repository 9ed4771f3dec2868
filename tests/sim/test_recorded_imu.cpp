// Recorded IMU track: resampling, axis rotation, attitude estimate, holding the last sample.
#include "walker/sim/recorded_imu.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <Eigen/Geometry>

namespace walker::sim {
namespace {

constexpr double kG = 9.80665;

/// n samples at 200 Hz: a ramp on every channel (sample i reads i, 2i, … on its axes), so
/// that any interpolation and any axis swap shows.
std::vector<msg::ImuSample> ramp(int n) {
  std::vector<msg::ImuSample> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    v[static_cast<std::size_t>(i)].accel_mps2 = Vec3(i, 2.0 * i, kG + 3.0 * i);
    v[static_cast<std::size_t>(i)].gyro_rps = Vec3(0.01 * i, -0.02 * i, 0.03 * i);
  }
  return v;
}

TEST(RecordedImuTrack, ResamplesLinearlyFrom200To400Hz) {
  const RecordedImuTrack t(ramp(11), 200.0, Mat3::Identity(), 400.0);
  EXPECT_EQ(t.sourceSize(), 11u);
  EXPECT_EQ(t.size(), 21);  // 0 … 50 ms every 2.5 ms
  EXPECT_DOUBLE_EQ(t.durationS(), 0.05);
  for (int k = 0; k < t.size(); ++k) {
    const msg::ImuSample s = t.sample(k);
    const double i = 0.5 * k;  // the source position of output sample k
    EXPECT_EQ(s.t_ns, k * 2'500'000LL);
    EXPECT_NEAR(s.accel_mps2.x(), i, 1e-5) << k;
    EXPECT_NEAR(s.accel_mps2.y(), 2.0 * i, 1e-5) << k;
    EXPECT_NEAR(s.accel_mps2.z(), kG + 3.0 * i, 1e-5) << k;
    EXPECT_NEAR(s.gyro_rps.z(), 0.03 * i, 1e-6) << k;
  }
}

TEST(RecordedImuTrack, HoldsItsLastSampleBeyondTheEndAndItsFirstBeforeTheStart) {
  const RecordedImuTrack t(ramp(11), 200.0, Mat3::Identity(), 400.0);
  const msg::ImuSample last = t.sample(t.size() - 1);
  for (std::int64_t k : {t.size(), t.size() + 1, t.size() + 100000}) {
    const msg::ImuSample s = t.sample(k);
    EXPECT_EQ(s.accel_mps2, last.accel_mps2);
    EXPECT_EQ(s.gyro_rps, last.gyro_rps);
    EXPECT_EQ(s.angle_rad, last.angle_rad);
    EXPECT_EQ(s.t_ns, k * 2'500'000LL);  // the time asked for, the values of the end
  }
  EXPECT_EQ(t.sample(-3).accel_mps2, t.sample(0).accel_mps2);
}

TEST(RecordedImuTrack, RotatesAccelerationAndRateIntoTheSensorFrame) {
  const Mat3 r = (Eigen::AngleAxisd(0.3, Vec3::UnitZ()) * Eigen::AngleAxisd(-0.7, Vec3::UnitX()))
                     .toRotationMatrix();
  const std::vector<msg::ImuSample> src = ramp(5);
  const RecordedImuTrack t(src, 200.0, r, 400.0);
  for (int i = 0; i < 5; ++i) {
    const msg::ImuSample s = t.sample(2 * i);  // on a source sample: no blending
    EXPECT_TRUE(s.accel_mps2.isApprox(r * src[static_cast<std::size_t>(i)].accel_mps2, 1e-6)) << i;
    EXPECT_LT((s.gyro_rps - r * src[static_cast<std::size_t>(i)].gyro_rps).norm(), 1e-6) << i;
  }
}

TEST(RecordedImuTrack, AttitudeIsTheTiltOfGravityAndTheIntegratedYawRate) {
  // A sensor pitched 0.3 rad nose down and rolled 0.2 rad, turning at 0.5 rad/s about its z.
  const double roll = 0.2, pitch = 0.3;
  const Mat3 world_from_sensor =
      (Eigen::AngleAxisd(pitch, Vec3::UnitY()) * Eigen::AngleAxisd(roll, Vec3::UnitX()))
          .toRotationMatrix();
  std::vector<msg::ImuSample> src(2001);  // 10 s
  for (auto& s : src) {
    s.accel_mps2 = world_from_sensor.transpose() * Vec3(0, 0, kG);
    s.gyro_rps = Vec3(0, 0, 0.5);
  }
  const RecordedImuTrack t(src, 200.0, Mat3::Identity(), 400.0);
  const msg::ImuSample s = t.sample(400);  // 1 s
  EXPECT_NEAR(s.angle_rad.x(), roll, 1e-6);
  EXPECT_NEAR(s.angle_rad.y(), pitch, 1e-6);
  EXPECT_NEAR(s.angle_rad.z(), 0.5, 1e-6);
  // Yaw wraps into (−π, π]: 5 rad after 10 s.
  EXPECT_NEAR(t.sample(t.size() - 1).angle_rad.z(), 5.0 - 2.0 * std::numbers::pi, 1e-5);
}

TEST(RecordedImuTrack, AttitudeFollowsATiltWithTheLowPassTimeConstant) {
  // Level for 1 s, then pitched 0.5 rad: after τ the estimate has covered 1 − 1/e of the step
  // (within the 5 ms sample and the small-angle non-linearity of atan2 on a blended vector).
  std::vector<msg::ImuSample> src(600);
  for (std::size_t i = 0; i < src.size(); ++i) {
    const double p = i < 200 ? 0.0 : 0.5;
    src[i].accel_mps2 = kG * Vec3(-std::sin(p), 0, std::cos(p));
  }
  const RecordedImuTrack t(src, 200.0, Mat3::Identity(), 400.0);
  EXPECT_NEAR(t.sample(398).angle_rad.y(), 0.0, 1e-9);  // the last level sample
  const double after_tau = t.sample(2 * (200 + 100)).angle_rad.y();
  EXPECT_NEAR(after_tau, 0.5 * (1.0 - std::exp(-1.0)), 0.03);
}

TEST(RecordedImuTrack, RefusesWhatItCannotPlay) {
  EXPECT_THROW(RecordedImuTrack({}, 200.0, Mat3::Identity(), 400.0), std::invalid_argument);
  EXPECT_THROW(RecordedImuTrack(ramp(3), 0.0, Mat3::Identity(), 400.0), std::invalid_argument);
  EXPECT_THROW(RecordedImuTrack(ramp(3), 200.0, Mat3::Identity(), -1.0), std::invalid_argument);
  Mat3 mirror = Mat3::Identity();
  mirror(1, 1) = -1.0;
  EXPECT_THROW(RecordedImuTrack(ramp(3), 200.0, mirror, 400.0), std::invalid_argument);
  std::vector<msg::ImuSample> bad = ramp(3);
  bad[2].gyro_rps.x() = std::numeric_limits<double>::quiet_NaN();
  try {
    RecordedImuTrack t(bad, 200.0, Mat3::Identity(), 400.0);
    FAIL() << "accepted a NaN";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sample 2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace walker::sim
