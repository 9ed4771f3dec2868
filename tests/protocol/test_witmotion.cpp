// WitMotion decoder: hand-computed packets, split reads, garbage, corruption, gaps, fuzzing.
#include "walker/protocol/witmotion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "alloc_counter.hpp"
#include "walker/util/rng.hpp"

namespace walker::protocol {
namespace {

using Bytes = std::vector<std::uint8_t>;

// Hand-computed (checksum = low byte of the sum of the first ten bytes):
// acceleration (0, 0, 2048) = (0, 0, 1 g), temperature 2500 = 25.00 °C:
//   0x55+0x51+0x08+0xC4+0x09 = 0x17B → 0x7B
const Bytes kAccel = {0x55, 0x51, 0x00, 0x00, 0x00, 0x00, 0x00, 0x08, 0xC4, 0x09, 0x7B};
// angular rate (16, −16, 0) = (0.9765625, −0.9765625, 0) °/s: 0x55+0x52+0x10+0xF0+0xFF = 0x2A6
const Bytes kGyro = {0x55, 0x52, 0x10, 0x00, 0xF0, 0xFF, 0x00, 0x00, 0x00, 0x00, 0xA6};
// angle (8192, −8192, 16384) = (45°, −45°, 90°): 0x55+0x53+0x20+0xE0+0x40 = 0x1E8
const Bytes kAngle = {0x55, 0x53, 0x00, 0x20, 0x00, 0xE0, 0x00, 0x40, 0x00, 0x00, 0xE8};
// time 24-01-01 12:30:45.500: 0x55+0x50+0x18+0x01+0x01+0x0C+0x1E+0x2D+0xF4+0x01 = 0x20B
const Bytes kTime = {0x55, 0x50, 0x18, 0x01, 0x01, 0x0C, 0x1E, 0x2D, 0xF4, 0x01, 0x0B};

Bytes cat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const auto& p : parts)
    out.insert(out.end(), p.begin(), p.end());
  return out;
}

/// Feeds all of `bytes` and collects the samples.
std::vector<msg::ImuSample> feedAll(WitMotionDecoder& d, const Bytes& bytes, std::int64_t t = 7) {
  std::vector<msg::ImuSample> out;
  std::span<const std::uint8_t> rest(bytes);
  while (!rest.empty()) {
    const auto r = d.feed(rest, t);
    EXPECT_GT(r.consumed, 0u);
    rest = rest.subspan(r.consumed);
    if (r.sample_ready) out.push_back(d.sample());
  }
  return out;
}

constexpr double kDeg = std::numbers::pi / 180.0;

void expectHandSample(const msg::ImuSample& s) {
  EXPECT_DOUBLE_EQ(s.accel_mps2.x(), 0.0);
  EXPECT_DOUBLE_EQ(s.accel_mps2.z(), kStandardGravity);
  EXPECT_DOUBLE_EQ(s.gyro_rps.x(), 0.9765625 * kDeg);
  EXPECT_DOUBLE_EQ(s.gyro_rps.y(), -0.9765625 * kDeg);
  EXPECT_DOUBLE_EQ(s.angle_rad.x(), 45.0 * kDeg);
  EXPECT_DOUBLE_EQ(s.angle_rad.y(), -45.0 * kDeg);
  EXPECT_DOUBLE_EQ(s.angle_rad.z(), 90.0 * kDeg);
}

TEST(WitMotionDecoder, DecodesHandComputedPacketsIntoOneTimeStampedSample) {
  WitMotionDecoder d;
  const auto samples = feedAll(d, cat({kAccel, kGyro, kAngle}), 123456789);
  ASSERT_EQ(samples.size(), 1u);
  expectHandSample(samples[0]);
  EXPECT_EQ(samples[0].t_ns, 123456789);
  EXPECT_EQ(d.counters().frames, 3u);
  EXPECT_EQ(d.counters().checksum_errors, 0u);
  EXPECT_EQ(d.counters().skipped_bytes, 0u);
}

TEST(WitMotionDecoder, EncoderProducesTheHandComputedBytes) {
  msg::ImuSample s;
  s.accel_mps2 = {0, 0, kStandardGravity};
  s.gyro_rps = {0.9765625 * kDeg, -0.9765625 * kDeg, 0};
  s.angle_rad = {45 * kDeg, -45 * kDeg, 90 * kDeg};
  std::array<std::uint8_t, kWitCycleMaxSize> out{};
  ASSERT_EQ(encodeWitMotionCycle(s, -1, out), 33u);
  EXPECT_EQ(Bytes(out.begin(), out.begin() + 33), cat({kAccel, kGyro, kAngle}));
  // 12:30:45.500 as a time packet leads the cycle.
  ASSERT_EQ(encodeWitMotionCycle(s, ((12 * 60 + 30) * 60 + 45) * 1000 + 500, out), 44u);
  EXPECT_EQ(Bytes(out.begin(), out.begin() + 11), kTime);
}

TEST(WitMotionDecoder, PacketsSplitAtEveryByteBoundaryDecodeTheSame) {
  const Bytes stream = cat({kTime, kAccel, kGyro, kAngle});
  for (std::size_t cut = 1; cut < stream.size(); ++cut) {
    WitMotionDecoder d;
    auto a = feedAll(d, Bytes(stream.begin(), stream.begin() + static_cast<long>(cut)));
    auto b = feedAll(d, Bytes(stream.begin() + static_cast<long>(cut), stream.end()));
    a.insert(a.end(), b.begin(), b.end());
    ASSERT_EQ(a.size(), 1u) << "cut at " << cut;
    expectHandSample(a[0]);
  }
  WitMotionDecoder one_by_one;
  int samples = 0;
  for (const std::uint8_t b : stream)
    samples += one_by_one.feed(std::span<const std::uint8_t>(&b, 1), 0).sample_ready ? 1 : 0;
  EXPECT_EQ(samples, 1);
}

TEST(WitMotionDecoder, GarbageBetweenPacketsIsSkippedCountedAndLosesNothing) {
  // Garbage with header bytes in it, so the decoder must try and reject false starts.
  const Bytes garbage = {0x00, 0x55, 0x51, 0xFF, 0x55, 0x13, 0x55, 0x55, 0x7B};
  WitMotionDecoder d;
  const auto samples = feedAll(d, cat({kAccel, kGyro, kAngle, garbage, kAccel, kGyro, kAngle}));
  ASSERT_EQ(samples.size(), 2u);
  expectHandSample(samples[1]);
  EXPECT_EQ(d.counters().frames, 6u);
  EXPECT_EQ(d.counters().resyncs, 1u);  // one episode of hunting
  EXPECT_EQ(d.counters().skipped_bytes, garbage.size());
  EXPECT_EQ(d.counters().incomplete_samples, 0u);
}

TEST(WitMotionDecoder, BadChecksumDropsThePacketAndTheCycleIsCountedIncomplete) {
  Bytes bad_gyro = kGyro;
  bad_gyro[10] ^= 0x01;
  WitMotionDecoder d;
  const auto samples = feedAll(d, cat({kAccel, bad_gyro, kAngle, kAccel, kGyro, kAngle}));
  ASSERT_EQ(samples.size(), 1u);
  expectHandSample(samples[0]);
  EXPECT_EQ(d.counters().checksum_errors, 1u);
  EXPECT_EQ(d.counters().incomplete_samples, 1u);  // accel + angle only, no sample
  EXPECT_EQ(d.counters().frames, 5u);
}

TEST(WitMotionDecoder, APacketStartingInsideATruncatedOneIsFound) {
  // The first five bytes of a packet, then a whole cycle: the good cycle's 0x55 lies inside
  // the first 11-byte window, and must not be discarded with the bad candidate.
  const Bytes truncated(kAccel.begin(), kAccel.begin() + 5);
  WitMotionDecoder d;
  const auto samples = feedAll(d, cat({kAccel, kGyro, kAngle, truncated, kAccel, kGyro, kAngle}));
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(d.counters().checksum_errors, 1u);
  EXPECT_EQ(d.counters().skipped_bytes, 5u);
}

TEST(WitMotionDecoder, UnusedPacketTypesAreIgnoredAndCounted) {
  Bytes mag = {0x55, 0x54, 1, 0, 2, 0, 3, 0, 0, 0, 0};
  unsigned sum = 0;
  for (int i = 0; i < 10; ++i)
    sum += mag[i];
  mag[10] = static_cast<std::uint8_t>(sum);
  WitMotionDecoder d;
  const auto samples = feedAll(d, cat({kAccel, kGyro, kAngle, mag, kAccel, kGyro, kAngle, mag}));
  EXPECT_EQ(samples.size(), 2u);
  EXPECT_EQ(d.counters().ignored_frames, 2u);
  EXPECT_EQ(d.counters().incomplete_samples, 0u);
}

TEST(WitMotionDecoder, TimePacketsRevealMissingCycles) {
  WitMotionDecoder d(WitMotionConfig{400.0, true});
  msg::ImuSample s;
  std::array<std::uint8_t, kWitCycleMaxSize> out{};
  Bytes stream;
  // 400 Hz: device times 0, 2.5, 5, 7.5 ms truncated to 0, 2, 5, 7; then cycles 10 and 12.5 ms
  // are lost, and 15 ms arrives: two samples missing.
  for (const std::int64_t ms : {0, 2, 5, 7, 15, 17}) {
    const std::size_t n = encodeWitMotionCycle(s, ms, out);
    stream.insert(stream.end(), out.begin(), out.begin() + static_cast<long>(n));
  }
  EXPECT_EQ(feedAll(d, stream).size(), 6u);
  EXPECT_EQ(d.counters().gaps, 2u);
}

/// The decoder's counters after cycles stamped with these device times (ms of the day).
WitMotionCounters afterDeviceTimes(std::initializer_list<std::int64_t> times_ms) {
  WitMotionDecoder d(WitMotionConfig{400.0, true});
  std::array<std::uint8_t, kWitCycleMaxSize> out{};
  Bytes stream;
  for (const std::int64_t ms : times_ms) {
    const std::size_t n = encodeWitMotionCycle(msg::ImuSample{}, ms, out);
    stream.insert(stream.end(), out.begin(), out.begin() + static_cast<long>(n));
  }
  EXPECT_EQ(feedAll(d, stream).size(), times_ms.size());
  return d.counters();
}

TEST(WitMotionDecoder, AClockSetBackIsCountedAsSuchAndLosesNoSamples) {
  // 5 s back at 12:00: once, as a step back; not the 34 million samples of a day's wrap.
  const WitMotionCounters back = afterDeviceTimes({43200000, 43200002, 43195005, 43195007});
  EXPECT_EQ(back.time_backwards, 1u);
  EXPECT_EQ(back.gaps, 0u);
  // One millisecond back is still back; a repeated time is neither back nor a gap.
  const WitMotionCounters one = afterDeviceTimes({1000, 1002, 1001, 1001});
  EXPECT_EQ(one.time_backwards, 1u);
  EXPECT_EQ(one.gaps, 0u);
  // Back across midnight (00:00:03 → 23:59:58) is back too.
  const WitMotionCounters midnight = afterDeviceTimes({3000, 3002, 86398000, 86398002});
  EXPECT_EQ(midnight.time_backwards, 1u);
  EXPECT_EQ(midnight.gaps, 0u);
}

TEST(WitMotionDecoder, MidnightAndForwardJumpsStillCountTheirGaps) {
  // 23:59:59.995 → 00:00:00.002: forward across midnight, two cycles (2.5 ms each) missing.
  const WitMotionCounters midnight = afterDeviceTimes({86399992, 86399995, 2});
  EXPECT_EQ(midnight.time_backwards, 0u);
  EXPECT_EQ(midnight.gaps, 2u);
  // +5 s is 2000 periods: 1999 missing (walkersim's imu_time_jump row counts them).
  const WitMotionCounters jump = afterDeviceTimes({1000, 6000});
  EXPECT_EQ(jump.time_backwards, 0u);
  EXPECT_EQ(jump.gaps, 1999u);
  // Just under half a day forward is forward (gaps); beyond half a day reads as a step back.
  EXPECT_EQ(afterDeviceTimes({0, 43199999}).time_backwards, 0u);
  EXPECT_EQ(afterDeviceTimes({0, 43200001}).time_backwards, 1u);
}

TEST(WitMotionDecoder, EncodeDecodeRoundTripIsWithinHalfAStepAndSaturates) {
  util::Rng rng(3);
  WitMotionDecoder d;
  std::array<std::uint8_t, kWitCycleMaxSize> out{};
  for (int i = 0; i < 1000; ++i) {
    msg::ImuSample s;
    s.accel_mps2 = {rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-100, 100)};
    s.gyro_rps = {rng.uniform(-30, 30), rng.uniform(-30, 30), rng.uniform(-30, 30)};
    s.angle_rad = {rng.uniform(-3.14, 3.14), rng.uniform(-1.5, 1.5), rng.uniform(-9, 9)};
    const std::size_t n = encodeWitMotionCycle(s, -1, out);
    const auto got = feedAll(d, Bytes(out.begin(), out.begin() + static_cast<long>(n)));
    ASSERT_EQ(got.size(), 1u);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(got[0].accel_mps2[k], s.accel_mps2[k], 0.5 * 16 * kStandardGravity / 32768);
      EXPECT_NEAR(got[0].gyro_rps[k], s.gyro_rps[k], 0.5 * 2000 * kDeg / 32768 + 1e-12);
      EXPECT_NEAR(std::remainder(got[0].angle_rad[k] - s.angle_rad[k], 2 * std::numbers::pi), 0.0,
                  0.5 * 180 * kDeg / 32768 + 1e-12);
    }
  }
  msg::ImuSample big;
  big.accel_mps2 = {1000, -1000, 0};  // ±100 g: beyond ±16 g full scale
  encodeWitMotionCycle(big, -1, out);
  const auto got = feedAll(d, Bytes(out.begin(), out.begin() + 33));
  EXPECT_NEAR(got[0].accel_mps2.x(), 16 * kStandardGravity, 0.01);
  EXPECT_NEAR(got[0].accel_mps2.y(), -16 * kStandardGravity, 0.01);
}

TEST(WitMotionDecoder, RandomBytesAreSurvivedWithFixedMemoryAndEveryByteCounted) {
  util::Rng rng(11);
  WitMotionDecoder d;
  Bytes noise(1 << 20);
  for (auto& b : noise)
    b = static_cast<std::uint8_t>(rng.next());
  std::size_t samples = 0;
  std::span<const std::uint8_t> rest(noise);
  while (!rest.empty()) {
    const auto r = d.feed(rest.first(std::min<std::size_t>(rest.size(), 1 + rng.next() % 64)), 0);
    ASSERT_GT(r.consumed, 0u);
    rest = rest.subspan(r.consumed);
    if (r.sample_ready) {
      ++samples;
      ASSERT_TRUE(d.sample().accel_mps2.allFinite());
    }
  }
  EXPECT_EQ(d.counters().bytes, noise.size());
  EXPECT_GT(d.counters().skipped_bytes, noise.size() / 2);
  // Good packets still decode right after a megabyte of noise.
  EXPECT_EQ(feedAll(d, cat({kAccel, kGyro, kAngle, kAccel, kGyro, kAngle})).size(), 2u);
  (void)samples;
}

TEST(WitMotionDecoder, FeedingAllocatesNothing) {
  WitMotionDecoder d;
  const Bytes stream = cat({kTime, kAccel, kGyro, kAngle, {0x00, 0x55, 0x12}, kAccel});
  test::AllocationCounter c;
  std::span<const std::uint8_t> rest(stream);
  while (!rest.empty())
    rest = rest.subspan(d.feed(rest, 0).consumed);
  EXPECT_EQ(c.count(), 0u);
}

}  // namespace
}  // namespace walker::protocol
