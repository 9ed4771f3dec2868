// tools/walker_udp_send.py (Python's struct, zlib and hmac: an implementation of the datagram
// format independent of ours) sending to UdpSpeedSource over loopback: values arrive bit for
// bit, HMACs verify, a wrong key is refused.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>

#include "child_process.hpp"
#include "walker/hal/hmac_sha256.hpp"
#include "walker/hal/udp_socket.hpp"
#include "walker/hal/udp_speed_source.hpp"

namespace walker::hal {
namespace {

const std::string kTool = std::string(WALKER_SOURCE_DIR) + "/tools/walker_udp_send.py";

class SenderTool : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(rx.bind({0x7F000001, 0}), "");
    to = toString(rx.local());
    dir = test::makeTempDir("walker_udp_tool_");
    std::ofstream(dir + "/key")
        << "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f\n";
    ::chmod((dir + "/key").c_str(), 0600);
  }
  int send(std::vector<std::string> args) {
    args.insert(args.begin(), {"/usr/bin/python3", kTool, "--to", to});
    test::ChildProcess p(args);
    return p.wait(30);
  }
  UdpSocket rx;
  std::string to, dir;
  MonotonicClock clock;
};

TEST_F(SenderTool, ItsDatagramsDecodeBitForBitAndVerify) {
  const HmacSha256 key(loadHmacKeyFile(dir + "/key"));
  UdpSpeedSource src(rx, clock, {{}, &key, 2'000'000'000});
  ASSERT_EQ(send({"--key-file", dir + "/key", "--count", "20", "pose", "20.125", "-0.5",
                  "0.7853981633974483", "0.1", "0.25", "-0.01"}),
            0);
  ASSERT_EQ(send({"--key-file", dir + "/key", "--count", "30", "speed", "0.3", "-0.05", "0.2"}), 0);
  msg::PatientSpeedSample sp;
  msg::RobotPoseSample pose;
  for (int i = 0; i < 5000 && src.stats().total().received < 50; ++i) {
    src.read(sp, pose);
    ::usleep(200);
  }
  EXPECT_EQ(src.stats().total().accepted, 50u);  // sequences count up per type
  EXPECT_EQ(src.stats().total().rejectedTotal(), 0u);
  EXPECT_EQ(pose.pose, Vec3(20.125, -0.5, 0.7853981633974483));
  EXPECT_EQ(pose.velocity, Vec3(0.1, 0.25, -0.01));
  EXPECT_EQ(sp.velocity, Vec3(0.3, -0.05, 0.2));
}

TEST_F(SenderTool, AnotherKeyOrNoKeyIsRefusedByAReceiverThatRequiresOne) {
  const HmacSha256 other(std::vector<std::uint8_t>(32, 9));
  UdpSpeedSource src(rx, clock, {{}, &other, 2'000'000'000});
  ASSERT_EQ(send({"--key-file", dir + "/key", "--count", "3", "speed", "0", "0", "0"}), 0);
  ASSERT_EQ(send({"--count", "2", "speed", "0", "0", "0"}), 0);
  msg::PatientSpeedSample sp;
  msg::RobotPoseSample pose;
  for (int i = 0; i < 1000 && src.stats().total().received < 5; ++i) {
    src.read(sp, pose);
    ::usleep(1000);
  }
  EXPECT_EQ(src.stats().total().accepted, 0u);
  EXPECT_EQ(src.stats().total().rejected[static_cast<int>(protocol::DatagramError::kBadHmac)], 3u);
  EXPECT_EQ(src.stats().total().rejected[static_cast<int>(protocol::DatagramError::kMissingHmac)],
            2u);
}

TEST_F(SenderTool, BadInputIsRefusedWithExitCode2) {
  EXPECT_EQ(send({"speed", "1", "2"}), 2);         // three values needed
  EXPECT_EQ(send({"speed", "nan", "0", "0"}), 2);  // not finite
}

}  // namespace
}  // namespace walker::hal
