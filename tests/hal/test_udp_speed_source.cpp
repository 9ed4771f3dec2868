// The speed/pose receiver over a real loopback UDP socket: every refusal reason is counted,
// the allowlist holds, the newest datagram of each type wins, and a flood costs bounded work.
#include "walker/hal/udp_speed_source.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "alloc_counter.hpp"
#include "walker/hal/hmac_sha256.hpp"
#include "walker/hal/udp_socket.hpp"

namespace walker::hal {
namespace {

using protocol::DatagramError;
using protocol::DatagramType;
using protocol::SpeedDatagram;

class UdpFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(rx.bind({0x7F000001, 0}), "");
    ASSERT_EQ(tx.openForSending(), "");
    to = rx.local();
    ASSERT_NE(to.port, 0);
  }
  std::vector<std::uint8_t> encode(const SpeedDatagram& d,
                                   const protocol::MessageAuthenticator* auth = nullptr) {
    std::vector<std::uint8_t> b(protocol::kDatagramMaxSize);
    b.resize(protocol::encodeDatagram(d, auth, b));
    return b;
  }
  void send(const std::vector<std::uint8_t>& b) { ASSERT_TRUE(tx.sendTo(b, to).ok()); }
  static SpeedDatagram speed(std::uint32_t seq, double vx) {
    SpeedDatagram d;
    d.sequence = seq;
    d.velocity = {vx, 0, 0};
    return d;
  }
  UdpSocket rx, tx;
  Endpoint to;
  MonotonicClock clock;
  msg::PatientSpeedSample sp;
  msg::RobotPoseSample pose;
};

TEST(UdpEndpoint, ParsesAndPrintsIpv4Endpoints) {
  const auto e = parseEndpoint("127.0.0.1:47800");
  ASSERT_TRUE(e);
  EXPECT_EQ(e->address, 0x7F000001u);
  EXPECT_EQ(e->port, 47800);
  EXPECT_EQ(toString(*e), "127.0.0.1:47800");
  EXPECT_FALSE(parseEndpoint("127.0.0.1"));
  EXPECT_FALSE(parseEndpoint("127.0.0.1:99999"));
  EXPECT_FALSE(parseEndpoint("localhost:47800"));
  EXPECT_FALSE(parseEndpoint("1.2.3.4:"));
}

TEST(UdpEndpoint, ABusyPortIsAnErrorNamingIt) {
  UdpSocket a, b;
  ASSERT_EQ(a.bind({0x7F000001, 0}), "");
  EXPECT_EQ(b.bind(a.local()), toString(a.local()) + ": Address already in use");
}

TEST_F(UdpFixture, TheNewestOfEachTypeWinsAndEachRefusalHasItsCounter) {
  UdpSpeedSource src(rx, clock, {});
  send(encode(speed(1, 0.1)));
  send(encode(speed(3, 0.3)));
  send(encode(speed(2, 0.2)));  // late
  send(encode(speed(3, 0.3)));  // replayed
  SpeedDatagram p;
  p.type = DatagramType::kRobotPose;
  p.sequence = 1;  // its own sequence space
  p.pose = {1, 2, 3};
  send(encode(p));
  auto bad = encode(speed(4, 0.4));
  bad[25] ^= 0xFF;
  send(bad);                              // CRC
  send({bad.begin(), bad.begin() + 10});  // truncated
  auto magic = encode(speed(5, 0.5));
  magic[1] = 'X';
  send(magic);
  send(std::vector<std::uint8_t>(300, 0x55));  // oversize
  send({});                                    // empty

  const SpeedUpdate u = src.read(sp, pose);
  EXPECT_TRUE(u.patient_speed);
  EXPECT_TRUE(u.robot_pose);
  EXPECT_DOUBLE_EQ(sp.velocity.x(), 0.3);
  EXPECT_EQ(pose.pose, Vec3(1, 2, 3));
  EXPECT_GT(sp.t_ns, 0);
  const UdpRoleStats s = src.stats().total();
  EXPECT_EQ(s.received, 10u);
  EXPECT_EQ(s.accepted, 3u);
  EXPECT_EQ(s.out_of_order, 1u);
  EXPECT_EQ(s.replayed, 1u);
  EXPECT_EQ(s.rejected[static_cast<int>(DatagramError::kBadCrc)], 1u);
  EXPECT_EQ(s.rejected[static_cast<int>(DatagramError::kTruncated)], 2u);
  EXPECT_EQ(s.rejected[static_cast<int>(DatagramError::kBadMagic)], 1u);
  EXPECT_EQ(s.oversize, 1u);
  EXPECT_EQ(s.received, s.accepted + s.rejectedTotal());
  EXPECT_FALSE(src.read(sp, pose).patient_speed);  // nothing new
}

TEST_F(UdpFixture, SendersOffTheAllowlistAreCountedAndIgnored) {
  UdpSpeedSource only_other(rx, clock, {{0x0A000001}, nullptr, 2'000'000'000});
  send(encode(speed(1, 0.1)));
  EXPECT_FALSE(only_other.read(sp, pose).patient_speed);
  EXPECT_EQ(only_other.stats().total().not_allowed, 1u);
  UdpSpeedSource loopback(rx, clock, {{0x0A000001, 0x7F000001}, nullptr, 2'000'000'000});
  send(encode(speed(1, 0.1)));
  EXPECT_TRUE(loopback.read(sp, pose).patient_speed);
}

TEST_F(UdpFixture, WithAKeyOnlyAuthenticDatagramsAreUsed) {
  const HmacSha256 key(std::vector<std::uint8_t>(32, 1));
  const HmacSha256 other(std::vector<std::uint8_t>(32, 2));
  UdpSpeedSource src(rx, clock, {{}, &key, 2'000'000'000});
  send(encode(speed(1, 0.1)));          // unsigned
  send(encode(speed(2, 0.2), &other));  // wrong key
  send(encode(speed(3, 0.3), &key));
  EXPECT_TRUE(src.read(sp, pose).patient_speed);
  EXPECT_DOUBLE_EQ(sp.velocity.x(), 0.3);
  EXPECT_EQ(src.stats().total().rejected[static_cast<int>(DatagramError::kMissingHmac)], 1u);
  EXPECT_EQ(src.stats().total().rejected[static_cast<int>(DatagramError::kBadHmac)], 1u);
}

TEST_F(UdpFixture, AFloodIsDrainedInBoundedChunksWithoutAllocating) {
  UdpSpeedSource src(rx, clock, {});
  for (std::uint32_t i = 1; i <= 200; ++i)
    send(encode(speed(i, i)));
  test::AllocationCounter c;
  src.read(sp, pose);
  EXPECT_EQ(c.count(), 0u);
  EXPECT_EQ(src.stats().total().received, static_cast<std::uint64_t>(UdpSpeedSource::kMaxPerCall));
  while (src.read(sp, pose).patient_speed) {
  }
  EXPECT_EQ(src.stats().total().received, 200u);
  EXPECT_DOUBLE_EQ(sp.velocity.x(), 200.0);
}

}  // namespace
}  // namespace walker::hal
