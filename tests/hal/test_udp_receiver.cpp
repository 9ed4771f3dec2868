// UdpReceiver over real loopback sockets (issue 22): the kernel files each datagram under its
// sender before walkerd reads it, the receiver thread hands the loop the newest valid sample,
// every datagram of a flood is counted — read and refused, or dropped by the kernel — and the
// loop's read() allocates nothing.
#include "walker/hal/udp_receiver.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "walker/hal/hmac_sha256.hpp"

namespace walker::hal {
namespace {

using protocol::DatagramType;
using protocol::SpeedDatagram;

constexpr std::uint32_t kLoopback = 0x7F000001;   // the sensors
constexpr std::uint32_t kElsewhere = 0x7F000002;  // 127.0.0.2: another sender on loopback

std::vector<std::uint8_t> encode(DatagramType type, std::uint32_t seq, double vx,
                                 const protocol::MessageAuthenticator* auth) {
  SpeedDatagram d;
  d.type = type;
  d.sequence = seq;
  d.pose = {1.0, 2.0, 0.5};
  d.velocity = {vx, 0.0, 0.0};
  std::vector<std::uint8_t> b(protocol::kDatagramMaxSize);
  b.resize(protocol::encodeDatagram(d, auth, b));
  return b;
}

class UdpReceiverTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(sensor.bind({kLoopback, 0}), "");
    ASSERT_EQ(stranger.bind({kElsewhere, 0}), "");
  }
  UdpReceiverOptions options(bool roles) {
    UdpReceiverOptions o;
    o.bind = {kLoopback, 0};
    if (roles) o.camera = o.ir = Endpoint{kLoopback, 0};
    o.buffer_bytes = 256 * 1024;
    o.filter.auth = &key;
    return o;
  }
  void send(UdpSocket& from, const std::vector<std::uint8_t>& b, const UdpReceiver& r) {
    ASSERT_TRUE(from.sendTo(b, r.local()).ok());
  }
  /// Reads until `done` holds (the receiver thread runs concurrently), at most 5 s.
  template <class Done>
  bool readUntil(UdpReceiver& r, Done done) {
    for (int i = 0; i < 5000; ++i) {
      const SpeedUpdate u = r.read(speed, pose);
      if (u.patient_speed) ++speed_updates;
      if (u.robot_pose) ++pose_updates;
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return false;
  }
  HmacSha256 key{randomHmacKey()};
  MonotonicClock clock;
  UdpSocket sensor, stranger;
  msg::PatientSpeedSample speed;
  msg::RobotPoseSample pose;
  int speed_updates = 0, pose_updates = 0;
};

TEST_F(UdpReceiverTest, TheNewestValidSampleOfEachStreamReachesTheLoop) {
  UdpReceiver r(clock, options(true));
  ASSERT_EQ(r.open(), "");
  ASSERT_EQ(r.start(), "");
  send(sensor, encode(DatagramType::kPatientSpeed, 1, 0.2, &key), r);
  send(sensor, encode(DatagramType::kRobotPose, 1, 0.4, &key), r);
  ASSERT_TRUE(readUntil(r, [&] { return speed_updates > 0 && pose_updates > 0; }));
  EXPECT_DOUBLE_EQ(speed.velocity.x(), 0.2);
  EXPECT_DOUBLE_EQ(pose.velocity.x(), 0.4);
  EXPECT_DOUBLE_EQ(pose.pose.y(), 2.0);
  EXPECT_GT(pose.t_ns, 0);
  // Nothing new: the loop's samples stay as they are, no update reported.
  const SpeedUpdate again = r.read(speed, pose);
  EXPECT_FALSE(again.patient_speed || again.robot_pose);
  EXPECT_EQ(r.stats().total().accepted, 2u);
}

TEST_F(UdpReceiverTest, AStrangersDatagramsAreCountedUnderTheirSenderAndNeverDecoded) {
  UdpReceiver r(clock, options(true));
  ASSERT_EQ(r.open(), "");
  ASSERT_EQ(r.start(), "");
  // Signed with the right key even: the kernel gave it to the catch-all, its address is no
  // sensor's.
  for (std::uint32_t i = 1; i <= 50; ++i)
    send(stranger, encode(DatagramType::kRobotPose, i, 0.9, &key), r);
  send(sensor, encode(DatagramType::kRobotPose, 1, 0.1, &key), r);
  ASSERT_TRUE(readUntil(
      r, [&] { return pose_updates > 0 && r.stats().role(UdpRole::kUnknown).received == 50; }));
  EXPECT_DOUBLE_EQ(pose.velocity.x(), 0.1);
  const UdpRoleStats& u = r.stats().role(UdpRole::kUnknown);
  EXPECT_EQ(u.unknown_sender, 50u);
  EXPECT_EQ(u.attacks, 50u);
  EXPECT_EQ(r.stats().role(UdpRole::kCamera).accepted, 1u);
  EXPECT_EQ(r.stats().sensor_checksum_errors, 0u);
}

TEST_F(UdpReceiverTest, WithoutRolesOneSocketTakesEverySender) {
  UdpReceiver r(clock, options(false));
  ASSERT_EQ(r.open(), "");
  ASSERT_EQ(r.start(), "");
  send(stranger, encode(DatagramType::kRobotPose, 1, 0.7, &key), r);
  ASSERT_TRUE(readUntil(r, [&] { return pose_updates > 0; }));
  EXPECT_DOUBLE_EQ(pose.velocity.x(), 0.7);
  EXPECT_EQ(r.stats().role(UdpRole::kCamera).accepted, 1u);
}

TEST_F(UdpReceiverTest, EveryDatagramOfABurstIsCountedReadOrDroppedByTheKernel) {
  auto o = options(true);
  o.buffer_bytes = 64 * 1024;  // a few hundred datagrams
  UdpReceiver r(clock, o);
  ASSERT_EQ(r.open(), "");
  // The thread not yet running: the burst overflows the catch-all's buffer for certain.
  constexpr int kBurst = 3000;
  const auto bad = encode(DatagramType::kRobotPose, 1, 0.0, nullptr);
  int sent = 0;
  for (int i = 0; i < kBurst; ++i)
    sent += stranger.sendTo(bad, r.local()).ok() ? 1 : 0;
  ASSERT_EQ(r.start(), "");
  // The kernel reports its drops with the next datagram queued after them (SO_RXQ_OVFL): one
  // more once the full buffer has been read.
  std::uint64_t read_before = 0;
  ASSERT_TRUE(readUntil(r, [&] {
    const std::uint64_t n = r.stats().role(UdpRole::kUnknown).received;
    const bool settled = n > 0 && n == read_before;
    read_before = n;
    return settled;
  }));
  send(stranger, bad, r);
  ++sent;
  ASSERT_TRUE(readUntil(r,
                        [&] {
                          const UdpRoleStats& u = r.stats().role(UdpRole::kUnknown);
                          return u.received + u.kernel_dropped == static_cast<std::uint64_t>(sent);
                        }))
      << "received " << r.stats().role(UdpRole::kUnknown).received << ", dropped "
      << r.stats().role(UdpRole::kUnknown).kernel_dropped << " of " << sent;
  EXPECT_GT(r.stats().role(UdpRole::kUnknown).kernel_dropped, 0u);
  EXPECT_EQ(r.stats().role(UdpRole::kCamera).received, 0u);
}

TEST_F(UdpReceiverTest, ABurstIsOneWakeUpNotOnePerDatagram) {
  UdpReceiver r(clock, options(true));
  ASSERT_EQ(r.open(), "");
  const auto d = encode(DatagramType::kRobotPose, 1, 0.0, &key);
  for (int i = 0; i < 200; ++i)
    send(stranger, d, r);
  ASSERT_EQ(r.start(), "");
  ASSERT_TRUE(readUntil(r, [&] { return r.stats().role(UdpRole::kUnknown).received == 200; }));
  EXPECT_LE(r.wakeups(), 2u);  // the first poll() finds all 200 waiting
}

TEST_F(UdpReceiverTest, TheLoopsReadAllocatesNothing) {
  UdpReceiver r(clock, options(true));
  ASSERT_EQ(r.open(), "");
  ASSERT_EQ(r.start(), "");
  send(sensor, encode(DatagramType::kRobotPose, 1, 0.3, &key), r);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  test::AllocationCounter counter;
  for (int i = 0; i < 100; ++i)
    r.read(speed, pose);
  EXPECT_EQ(counter.count(), 0u);
}

TEST_F(UdpReceiverTest, AClampedReceiveBufferIsOneWarningWithTheSizeObtained) {
  // Root may force any size (SO_RCVBUFFORCE), so the check runs in a child that dropped to
  // "nobody": the plain SO_RCVBUF is capped at net.core.rmem_max.
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(fds[0]);
    if (::geteuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0)) ::_exit(3);
    MonotonicClock c;
    UdpReceiverOptions o;
    o.bind = {kLoopback, 0};
    o.camera = Endpoint{kLoopback, 0};
    o.buffer_bytes = std::size_t{64} << 20;
    UdpReceiver r(c, o);
    if (!r.open().empty()) ::_exit(4);
    std::string w;
    for (const auto& line : r.warnings())
      w += line + "\n";
    const ssize_t n = ::write(fds[1], w.data(), w.size());
    ::_exit(n == static_cast<ssize_t>(w.size()) ? 0 : 5);
  }
  ::close(fds[1]);
  std::string got;
  char ch;
  while (::read(fds[0], &ch, 1) == 1)
    got += ch;
  ::close(fds[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  EXPECT_EQ(std::count(got.begin(), got.end(), '\n'), 1) << got;  // one, not one per socket
  EXPECT_NE(got.find("hal.udp.receive_buffer_kib: asked for 65536 KiB, the kernel gave "),
            std::string::npos)
      << got;
}

TEST_F(UdpReceiverTest, ABusyPortIsAnErrorNamingTheEndpoint) {
  UdpSocket holder;
  ASSERT_EQ(holder.bind({kLoopback, 0}), "");
  auto o = options(false);
  o.bind = holder.local();
  UdpReceiver r(clock, o);
  EXPECT_NE(r.open().find(toString(holder.local())), std::string::npos);
  EXPECT_NE(r.start(), "");  // nothing to receive on: refused, not a silent thread
}

}  // namespace
}  // namespace walker::hal
