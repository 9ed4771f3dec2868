// SlcanBus against the simulated SLCAN adapter and drives (sim::DeviceSimulator through SimHal,
// on the virtual clock): the start-up close a strict adapter refuses is not a bus error, the
// status flags are asked for and reach busState(), and a bus that delivers nothing — at
// another bitrate, or drives that stopped answering — is named silent, not active.
#include "walker/hal/slcan_bus.hpp"

#include <gtest/gtest.h>

#include "walker/app/walker_config.hpp"
#include "walker/hal/sim_hal.hpp"

namespace walker::hal {
namespace {

const sim::SimParams& simParams() {
  static const app::WalkerConfig c =
      app::loadConfig(std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml");
  return c.sim;
}

struct Adapter {
  explicit Adapter(const sim::DeviceSimParams& d, SlcanSettings s = {})
      : hal(simParams(), d), bus(hal.can(), s) {
    open_error = bus.open(hal.clock());
  }
  /// `seconds` of 10 ms cycles as the daemon runs them: receive everything, then service.
  void run(double seconds) {
    for (long k = 0; k < std::lround(seconds * 100.0); ++k) {
      hal.clock().sleepUntil(hal.clock().nowNs() + 10'000'000);
      protocol::CanFrame f;
      while (bus.receive(f) == IoStatus::kOk) {
      }
      bus.service(hal.clock().nowNs());
    }
  }
  SimHal hal;
  SlcanBus bus;
  std::string open_error;
};

sim::DeviceSimParams strictAdapter() {
  sim::DeviceSimParams d;
  d.slcan_strict_close = true;
  return d;
}

TEST(SlcanBus, AStrictAdaptersBelToTheStartUpCloseIsNotAnErrorFrame) {
  for (const bool replies : {true, false}) {
    SCOPED_TRACE(replies ? "expect_replies" : "no expect_replies");
    SlcanSettings s;
    s.expect_replies = replies;
    Adapter a(strictAdapter(), s);
    ASSERT_EQ(a.open_error, "");
    a.run(0.5);
    EXPECT_EQ(a.bus.replies().close_refused, 1u);
    EXPECT_EQ(a.bus.stats().error_frames, 0u);
    EXPECT_GT(a.bus.stats().rx_frames, 0u);
    EXPECT_EQ(a.bus.busState(), BusState::kActive);
    // A BEL after that is an error again: a refused frame.
    sim::WireFaults f;
    f.can_error_probability = 1.0;
    ASSERT_TRUE(a.hal.devices().setFaults(f));
    a.bus.send(protocol::CanFrame{});
    a.run(0.05);
    EXPECT_EQ(a.bus.stats().error_frames, 1u);
  }
}

TEST(SlcanBus, ALenientAdaptersCrToTheCloseIsNotCountedAsARefusal) {
  SlcanSettings s;
  s.expect_replies = false;
  Adapter a({}, s);
  ASSERT_EQ(a.open_error, "");
  a.run(0.2);
  EXPECT_EQ(a.bus.replies().close_refused, 0u);
  EXPECT_EQ(a.bus.stats().error_frames, 0u);
}

TEST(SlcanBus, StatusFlagsAreAskedForEveryPeriodAndReachTheBusState) {
  Adapter a({});
  ASSERT_EQ(a.open_error, "");
  a.run(1.0);
  // One F at the first service after open, then one every 100 ms: 10 in 1 s, all answered.
  EXPECT_EQ(a.bus.replies().status_requests, 10u);
  EXPECT_GE(a.bus.replies().status_replies, 9u);
  EXPECT_EQ(a.bus.busState(), BusState::kActive);
  sim::WireFaults f;
  f.can_status_flags = protocol::kSlcanErrorPassive | protocol::kSlcanDataOverrun;
  ASSERT_TRUE(a.hal.devices().setFaults(f));
  a.run(0.2);
  EXPECT_EQ(a.bus.busState(), BusState::kPassive);
  EXPECT_GE(a.bus.stats().rx_overflows, 1u);
  ASSERT_TRUE(a.hal.devices().setFaults({}));
  a.run(0.2);
  EXPECT_EQ(a.bus.busState(), BusState::kActive);
}

TEST(SlcanBus, AnAdapterAtAnotherBitrateThanTheBusIsSilentNotActive) {
  sim::DeviceSimParams d;
  d.can_bitrate = 500000;
  SlcanSettings s;
  s.bitrate = 250000;
  Adapter a(d, s);
  ASSERT_EQ(a.open_error, "");  // the adapter accepts S and O: nothing says it is wrong yet
  a.run(0.05);
  // Within the silence timeout only the adapter's flags speak: error-passive (every frame it
  // sent went unacknowledged).
  EXPECT_EQ(a.bus.busState(), BusState::kPassive);
  a.run(0.1);
  EXPECT_EQ(a.bus.stats().rx_frames, 0u);
  EXPECT_EQ(a.bus.busState(), BusState::kSilent);
  EXPECT_EQ(a.bus.stats().silent_events, 1u);
  // The adapter's own view: every transmission a bus error, the controller error-passive.
  EXPECT_NE(a.bus.replies().last_status_flags & protocol::kSlcanErrorPassive, 0);
  EXPECT_GT(a.bus.stats().error_frames, 0u);
  EXPECT_GT(a.hal.devices().stats().can_silenced_frames, 0u);

  sim::DeviceSimParams same;
  same.can_bitrate = 250000;
  Adapter b(same, s);
  b.run(0.5);
  EXPECT_GT(b.bus.stats().rx_frames, 0u);
  EXPECT_EQ(b.bus.busState(), BusState::kActive);
  EXPECT_EQ(b.bus.stats().silent_events, 0u);
}

TEST(SlcanBus, DrivesThatStopAnsweringMakeTheBusSilentUntilTheyAnswerAgain) {
  Adapter a({});
  ASSERT_EQ(a.open_error, "");
  a.run(0.5);
  EXPECT_EQ(a.bus.busState(), BusState::kActive);
  sim::WireFaults f;
  f.can_silent = true;
  ASSERT_TRUE(a.hal.devices().setFaults(f));
  // Feedback every 10 ms: the last frame arrived within a cycle of the fault; silent once
  // 100 ms (the timeout) have passed without one, not before.
  a.run(0.09);
  EXPECT_EQ(a.bus.busState(), BusState::kActive);
  a.run(0.03);
  EXPECT_EQ(a.bus.busState(), BusState::kSilent);
  ASSERT_TRUE(a.hal.devices().setFaults({}));
  a.run(0.05);
  EXPECT_EQ(a.bus.busState(), BusState::kActive);
  EXPECT_EQ(a.bus.stats().silent_events, 1u);
}

TEST(SlcanBus, SilenceDetectionCanBeSwitchedOff) {
  sim::DeviceSimParams d;
  d.faults.can_silent = true;
  SlcanSettings s;
  s.silence_timeout_ns = 0;
  Adapter a(d, s);
  a.run(0.5);
  EXPECT_EQ(a.bus.stats().rx_frames, 0u);
  EXPECT_EQ(a.bus.busState(), BusState::kActive);
}

}  // namespace
}  // namespace walker::hal
