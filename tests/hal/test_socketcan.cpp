// SocketCAN transport against real kernel CAN sockets. This machine's kernel has no AF_CAN, so
// tests/vm/run-socketcan-vm.sh boots Debian's kernel in qemu (TCG) with vcan0/vcan1 and runs
// this binary inside; outside the VM only the "no SocketCAN here" error is checked and the rest
// is skipped, saying why.
#include "walker/hal/socketcan_bus.hpp"

#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "alloc_counter.hpp"
#include "child_process.hpp"
#include "interop_frames.hpp"
#include "walker/hal/drive_link.hpp"

namespace walker::hal {
namespace {

bool kernelHasSocketCan() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return false;
  ::close(fd);
  return true;
}

std::string interface(const char* fallback = "vcan0") {
  const char* e = std::getenv("WALKER_CAN_INTERFACE");
  return e != nullptr ? e : fallback;
}

#define REQUIRE_VCAN(name)                                                                    \
  if (!kernelHasSocketCan())                                                                  \
    GTEST_SKIP() << "this kernel has no AF_CAN: run tests/vm/run-socketcan-vm.sh (make test " \
                    "does when qemu is installed)";                                           \
  if (::if_nametoindex(name) == 0) GTEST_SKIP() << name << " does not exist"

/// Receives one frame, waiting up to a second.
bool receiveWithin(SocketCanBus& bus, protocol::CanFrame& f) {
  for (int i = 0; i < 10000; ++i) {
    if (bus.receive(f) == IoStatus::kOk) return true;
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  return false;
}

protocol::CanFrame ordinary(std::uint64_t i, std::uint64_t seed) {
  protocol::CanFrame f = test::interopFrame(i, seed);
  if (f.extended) f.id &= 0x0FFFFFFF;  // never in the python peer's 0x1A______ range
  return f;
}

/// Sends a raw error frame, as a CAN controller driver would report one.
void injectError(const std::string& ifname, canid_t cls, std::uint8_t crtl = 0) {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  ASSERT_GE(fd, 0);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(::if_nametoindex(ifname.c_str()));
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  can_frame cf{};
  cf.can_id = CAN_ERR_FLAG | cls;
  cf.len = CAN_ERR_DLC;
  cf.data[1] = crtl;
  ASSERT_EQ(::write(fd, &cf, sizeof cf), static_cast<ssize_t>(sizeof cf)) << std::strerror(errno);
  ::close(fd);
}

TEST(SocketCan, OpenErrorsNameTheInterfaceAndTheReason) {
  SocketCanBus bus;
  if (!kernelHasSocketCan()) {
    const std::string e = bus.open("can0");
    EXPECT_NE(e.find("can0: this kernel has no SocketCAN"), std::string::npos) << e;
  } else {
    EXPECT_EQ(bus.open("walkernope0"), "walkernope0: no such CAN interface (No such device)");
  }
  EXPECT_EQ(bus.busState(), BusState::kDown);
  EXPECT_EQ(bus.open("a-name-longer-than-ifnamsiz"),
            "\"a-name-longer-than-ifnamsiz\": not a valid network interface name");
  protocol::CanFrame f;
  EXPECT_EQ(bus.send(f), IoStatus::kClosed);
  EXPECT_EQ(bus.receive(f), IoStatus::kClosed);
}

TEST(SocketCan, FramesPassBetweenTwoSocketsUnalteredBothWays) {
  REQUIRE_VCAN(interface().c_str());
  SocketCanBus a, b;
  ASSERT_EQ(a.open(interface()), "");
  ASSERT_EQ(b.open(interface()), "");
  EXPECT_EQ(a.busState(), BusState::kActive);
  for (int dir = 0; dir < 2; ++dir) {
    SocketCanBus& tx = dir == 0 ? a : b;
    SocketCanBus& rx = dir == 0 ? b : a;
    for (std::uint64_t i = 0; i < 5000; ++i) {
      const protocol::CanFrame sent = ordinary(i, 11 + static_cast<std::uint64_t>(dir));
      ASSERT_EQ(tx.send(sent), IoStatus::kOk) << i;
      protocol::CanFrame got;
      ASSERT_TRUE(receiveWithin(rx, got)) << "frame " << i << " lost";
      ASSERT_EQ(got, sent) << "frame " << i << " altered";
    }
  }
  EXPECT_EQ(a.stats().tx_frames, 5000u);
  EXPECT_EQ(b.stats().rx_frames, 5000u);
  protocol::CanFrame none;
  EXPECT_EQ(a.receive(none), IoStatus::kWouldBlock);  // a socket does not hear itself
}

TEST(SocketCan, SendAndReceiveAllocateNothing) {
  REQUIRE_VCAN(interface().c_str());
  SocketCanBus a, b;
  ASSERT_EQ(a.open(interface()), "");
  ASSERT_EQ(b.open(interface()), "");
  protocol::CanFrame f = ordinary(3, 1), got;
  test::AllocationCounter c;
  for (int i = 0; i < 100; ++i) {
    a.send(f);
    b.receive(got);
  }
  EXPECT_EQ(c.count(), 0u);
}

TEST(SocketCan, ErrorWarningPassiveBusOffAndRestartAreReported) {
  REQUIRE_VCAN(interface().c_str());
  SocketCanBus bus;
  ASSERT_EQ(bus.open(interface()), "");
  protocol::CanFrame f;
  injectError(interface(), CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING);
  ::usleep(1000);
  EXPECT_EQ(bus.receive(f), IoStatus::kWouldBlock);  // consumed, not handed out as data
  EXPECT_EQ(bus.busState(), BusState::kWarning);
  injectError(interface(), CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE);
  ::usleep(1000);
  bus.receive(f);
  EXPECT_EQ(bus.busState(), BusState::kPassive);
  injectError(interface(), CAN_ERR_BUSOFF);
  ::usleep(1000);
  bus.receive(f);
  EXPECT_EQ(bus.busState(), BusState::kBusOff);
  EXPECT_EQ(bus.stats().bus_off_events, 1u);
  injectError(interface(), CAN_ERR_RESTARTED);
  injectError(interface(), CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW);
  ::usleep(1000);
  bus.receive(f);
  EXPECT_EQ(bus.busState(), BusState::kActive);
  EXPECT_EQ(bus.stats().rx_overflows, 1u);
  EXPECT_EQ(bus.stats().error_frames, 5u);
}

TEST(SocketCan, AnErrorStormIsHandledInBoundedSteps) {
  REQUIRE_VCAN(interface().c_str());
  SocketCanBus bus;
  ASSERT_EQ(bus.open(interface()), "");
  for (int i = 0; i < 100; ++i)
    injectError(interface(), CAN_ERR_PROT);
  ::usleep(5000);
  protocol::CanFrame f;
  int calls = 0;
  while (bus.stats().error_frames < 100 && calls < 100) {
    bus.receive(f);
    ++calls;
  }
  EXPECT_EQ(bus.stats().error_frames, 100u);
  EXPECT_GE(calls, 7);  // at most 16 error frames per call
}

TEST(SocketCan, AnInterfaceThatGoesDownIsReportedAndRecovers) {
  REQUIRE_VCAN("vcan1");
  SocketCanBus bus;
  ASSERT_EQ(bus.open("vcan1"), "");
  ASSERT_EQ(std::system("ip link set vcan1 down"), 0);
  protocol::CanFrame f = ordinary(1, 1);
  EXPECT_EQ(bus.send(f), IoStatus::kError);
  EXPECT_EQ(bus.busState(), BusState::kDown);
  EXPECT_EQ(bus.stats().tx_dropped, 1u);
  ASSERT_EQ(std::system("ip link set vcan1 up"), 0);
  EXPECT_EQ(bus.send(f), IoStatus::kOk);
  EXPECT_EQ(bus.busState(), BusState::kActive);
}

TEST(SocketCan, DriveLinkSpeaksTheWalkerMessagesOverRealSockets) {
  REQUIRE_VCAN(interface().c_str());
  SocketCanBus daemon_side, drive_side;
  ASSERT_EQ(daemon_side.open(interface()), "");
  ASSERT_EQ(drive_side.open(interface()), "");
  MonotonicClock clock;
  DriveLink link(daemon_side, clock);
  ASSERT_EQ(link.write(Vec4(12.5, -3, 0, 60), 1, true), IoStatus::kOk);
  protocol::CanFrame f;
  ASSERT_TRUE(receiveWithin(drive_side, f));
  protocol::WheelCommandFrame cmd;
  ASSERT_EQ(protocol::decode(f, cmd), protocol::FrameError::kOk);
  EXPECT_NEAR(cmd.force_n[0], 12.5, 1e-9);
  EXPECT_NEAR(cmd.force_n[3], 60.0, 1e-9);
  ASSERT_TRUE(receiveWithin(drive_side, f));
  protocol::HeartbeatFrame hb;
  ASSERT_EQ(protocol::decode(f, hb), protocol::FrameError::kOk);
  EXPECT_TRUE(hb.enable);
  protocol::CanFrame fb, st;
  protocol::encode(protocol::DriveFeedbackFrame{Vec4(0.1, 0.2, 0.3, 0.4)}, fb);
  protocol::encode(protocol::DriveStatusFrame{9, protocol::DriveState::kEnabled, 0, 0}, st);
  drive_side.send(fb);
  drive_side.send(st);
  ::usleep(2000);
  EXPECT_EQ(link.drain(), 2);
  EXPECT_NEAR(link.report().wheel_speed_mps[2], 0.3, 1e-9);
  EXPECT_EQ(link.report().status.counter, 9);
}

TEST(SocketCan, PythonCanSocketcanPeerEchoesEveryFrameUnaltered) {
  REQUIRE_VCAN(interface().c_str());
  const char* ready = std::getenv("WALKER_PYTHON_CAN_READY");
  if (ready == nullptr)
    GTEST_SKIP() << "no python-can peer running (the VM script starts one: "
                    "WALKER_PYTHON_CAN_READY names its ready file)";
  ASSERT_TRUE(test::waitForPath(ready, 300)) << "python-can peer never became ready";
  SocketCanBus bus;
  ASSERT_EQ(bus.open(interface()), "");
  constexpr int kFrames = 2000;
  constexpr int kWindow = 8;  // outstanding frames: the peer's socket buffer never overflows
  int sent = 0, got = 0, altered = 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto frame = [](int i) {
    protocol::CanFrame f = test::interopFrame(static_cast<std::uint64_t>(i), 21);
    f.extended = true;
    f.id = 0x1A000000U | (f.id & 0x00FFFFF0U) | static_cast<std::uint32_t>(i % 16);
    return f;
  };
  while (got < kFrames && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(240)) {
    while (sent < kFrames && sent - got < kWindow) {
      ASSERT_EQ(bus.send(frame(sent)), IoStatus::kOk);
      ++sent;
    }
    protocol::CanFrame f;
    if (bus.receive(f) == IoStatus::kOk) {
      if (!(f == frame(got))) ++altered;
      ++got;
    } else {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }
  protocol::CanFrame stop;
  stop.extended = true;
  stop.id = 0x1AFFFFFF;
  stop.dlc = 4;
  std::memcpy(stop.data.data(), "STOP", 4);
  bus.send(stop);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("python-can socketcan peer: %d of %d frames echoed back, %d altered, %.2f s\n", got,
              kFrames, altered, s);
  EXPECT_EQ(got, kFrames);
  EXPECT_EQ(altered, 0);
}

}  // namespace
}  // namespace walker::hal
