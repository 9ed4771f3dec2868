// Interoperability: walkerd's SLCAN transport and python-can's slcan interface (Debian
// python3-can, a peer nobody here wrote) on the two ends of a socat pseudo-terminal pair,
// 10 000 frames each way — standard, extended, remote, every DLC — none lost or altered.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "child_process.hpp"
#include "interop_frames.hpp"
#include "walker/hal/serial_port.hpp"
#include "walker/hal/slcan_bus.hpp"

namespace walker::hal {
namespace {

constexpr int kFrames = 10000;

TEST(SlcanInterop, PythonCanAndOursExchange10000FramesEachWayNoneLostOrAltered) {
  if (!test::onPath("socat")) GTEST_SKIP() << "socat not installed (tools/install-deps.sh)";
  if (!test::pythonHas("can, serial"))
    GTEST_SKIP() << "/usr/bin/python3 lacks python3-can / python3-serial (tools/install-deps.sh)";
  const std::string dir = test::makeTempDir("walker_slcan_");
  ASSERT_FALSE(dir.empty());
  test::ChildProcess socat(
      {"socat", "pty,raw,echo=0,link=" + dir + "/ours", "pty,raw,echo=0,link=" + dir + "/python"});
  ASSERT_TRUE(test::waitForPath(dir + "/ours", 10) && test::waitForPath(dir + "/python", 10));

  SerialPort port({dir + "/ours", 115200, {}});
  ASSERT_EQ(port.open(), "");
  MonotonicClock clock;
  // python-can is a host like us, not an adapter: it sends no replies to our commands, and
  // is asked for no status flags (F) nor expected to keep the bus busy (no silence watch).
  SlcanBus bus(port, {500000, false, 500'000'000, 0, 0});
  ASSERT_EQ(bus.open(clock), "");
  test::ChildProcess python(
      {"/usr/bin/python3",
       std::string(WALKER_SOURCE_DIR) + "/tests/interop/python_can_slcan_peer.py", dir + "/python",
       std::to_string(kFrames)});
  ASSERT_TRUE(python.started());

  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  int received = 0;
  int altered = 0;
  while (received < kFrames && elapsed() < 120) {
    protocol::CanFrame f;
    if (bus.receive(f) == IoStatus::kOk) {
      if (!(f == test::interopFrame(static_cast<std::uint64_t>(received), 1))) ++altered;
      ++received;
    } else {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }
  const double rx_s = elapsed();
  int sent = 0;
  while (sent < kFrames && elapsed() < 240) {
    const IoStatus s = bus.send(test::interopFrame(static_cast<std::uint64_t>(sent), 2));
    if (s == IoStatus::kOk) {
      ++sent;
    } else {
      ASSERT_EQ(s, IoStatus::kWouldBlock);  // the peer reads slowly: wait, never lose
      bus.service(clock.nowNs());
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }
  int python_rc = -1;
  while (elapsed() < 240 && (python_rc = python.wait(0.1)) == -1)
    bus.service(clock.nowNs());  // keep flushing what is still buffered
  std::printf(
      "ours: received %d of %d (%d altered) in %.2f s, sent %d (transmit buffer full %llu times)\n",
      received, kFrames, altered, rx_s, sent,
      static_cast<unsigned long long>(bus.stats().tx_dropped));
  EXPECT_EQ(received, kFrames);
  EXPECT_EQ(altered, 0);
  EXPECT_EQ(sent, kFrames);
  EXPECT_EQ(bus.parser().malformed, 0u);
  EXPECT_EQ(python_rc, 0) << "python-can lost or altered frames (its output is above)";
}

}  // namespace
}  // namespace walker::hal
