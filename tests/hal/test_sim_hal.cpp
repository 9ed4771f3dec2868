// The in-process simulated HAL: the real protocol adapters (WitMotionImu, UdpSpeedSource,
// SlcanBus, DriveLink) against the simulated walker's wires, on the virtual clock, driven by the
// daemon's own loop (held in IDLE, as hal-check runs it). Counts are exact, faults are seen by
// the counters that should see them, and the tracking controller closed through the protocols
// (a SimSession) tracks the path as it does alone on the plant.
#include "walker/hal/sim_hal.hpp"

#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "walker/app/control_loop.hpp"
#include "walker/app/cycle_setup.hpp"
#include "walker/app/scenario.hpp"
#include "walker/app/walker_config.hpp"
#include "walker/hal/drive_link.hpp"
#include "walker/hal/hmac_sha256.hpp"
#include "walker/hal/slcan_bus.hpp"
#include "walker/hal/udp_speed_source.hpp"
#include "walker/hal/witmotion_imu.hpp"

namespace walker::hal {
namespace {

const std::string kConfig = std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml";

const app::WalkerConfig& config() {
  static const app::WalkerConfig c = app::loadConfig(kConfig);
  return c;
}

app::CycleOptions heldIdle() {
  app::CycleOptions o;
  o.hold_idle = true;
  o.load_fall_model = false;
  return o;
}

/// Everything the daemon would open, on the simulated wires.
struct Rig {
  explicit Rig(const sim::DeviceSimParams& d = {},
               const protocol::MessageAuthenticator* sign = nullptr,
               const protocol::MessageAuthenticator* verify = nullptr,
               bool compute_overruns = false)
      : hal(config().sim, d, sign),
        imu(hal.imu(), hal.clock()),
        speed(hal.udp(), hal.clock(), UdpSpeedOptions{{}, verify, 2'000'000'000}),
        bus(hal.can(), SlcanSettings{}),
        drives(bus, hal.clock()),
        cycle(std::make_unique<cycle::ControlCycle>(
            app::makeCycleSetup(config(), kConfig, heldIdle()))),
        loop({hal.clock(), imu, speed, drives}, *cycle, timer,
             app::LoopOptions{100.0, compute_overruns}) {
    open_error = bus.open(hal.clock());
  }
  SimHal hal;
  WitMotionImu imu;
  UdpSpeedSource speed;
  SlcanBus bus;
  DriveLink drives;
  std::unique_ptr<cycle::ControlCycle> cycle;
  MonotonicClock timer;
  app::ControlLoop loop;
  std::string open_error;
  const app::LoopCounters& run(double s) {
    for (long k = 0; k < std::lround(s * 100.0); ++k)
      loop.runCycle(control::OperatorCommand::kNone);
    return loop.counters();
  }
};

TEST(SimHal, EverySensorSampleArrivesThroughTheProtocolsWithoutFaults) {
  Rig r;
  ASSERT_EQ(r.open_error, "");
  EXPECT_TRUE(r.hal.devices().canChannelOpen());
  const auto s = r.run(10.0);
  const auto& dev = r.hal.devices().stats();
  EXPECT_EQ(s.cycles, 1000u);
  // Cycles at 0 … 9.99 s see the samples of 0 … 9.99 s: 3997 at 400 Hz, every one of them.
  EXPECT_EQ(dev.imu_samples, 3997u);
  EXPECT_EQ(s.imu_samples, 3997u);
  EXPECT_EQ(r.imu.decoder().samples, s.imu_samples);
  EXPECT_EQ(r.imu.decoder().checksum_errors + r.imu.decoder().gaps +
                r.imu.decoder().incomplete_samples + r.imu.decoder().skipped_bytes,
            0u);
  EXPECT_EQ(s.max_imu_per_cycle, 4);
  EXPECT_EQ(s.imu_out_of_order, 0u);
  EXPECT_GE(s.speed_updates, 999u);
  EXPECT_GE(s.pose_updates, 999u);
  EXPECT_EQ(r.speed.stats().total().rejectedTotal(), 0u);
  // Drives: 100 Hz feedback + 10 Hz status; our command + heartbeat each cycle, all acked.
  EXPECT_GE(r.drives.stats().feedback, 999u);
  EXPECT_GE(r.drives.stats().status, 99u);
  EXPECT_EQ(r.drives.stats().status_counter_gaps, 0u);
  EXPECT_EQ(dev.commands, 1000u);
  EXPECT_EQ(dev.heartbeats, 1000u);
  EXPECT_EQ(r.bus.stats().error_frames, 0u);
  EXPECT_EQ(r.bus.parser().malformed, 0u);
  EXPECT_GE(r.bus.replies().tx_acks, 1998u);  // the last cycle's acks are still unread
  EXPECT_EQ(r.drives.report().status.state, protocol::DriveState::kDisabled);  // enable off
}

TEST(SimHal, TheTrackingControllerClosedThroughTheProtocolsTracksThePath) {
  app::SimSessionOptions o = app::sessionOptionsFor("tracking");
  app::SimSession session(config(), kConfig, o);
  session.run(20.0);
  const sim::RunSummary s = session.summary();
  EXPECT_EQ(session.output().decision.mode, control::Mode::kTrack);
  EXPECT_EQ(session.drives().report().status.state, protocol::DriveState::kEnabled);
  EXPECT_EQ(session.hal().devices().stats().drive_timeouts, 0u);
  // Alone on the plant (docs/results.md, foundation) the same controller holds 3.4 mm RMS;
  // through the wire it sees quantised forces and one cycle more of latency, and must stay
  // close.
  EXPECT_LT(s.rms_position_error_m, 0.02);
  EXPECT_GT(s.tracking_cycles, 1400);
}

TEST(SimHal, AStalledDaemonTripsTheDrivesTimeoutAndTheSupervisorStopsTheWalker) {
  app::SimSession session(config(), kConfig, app::sessionOptionsFor("tracking"));
  session.run(1.0);
  EXPECT_EQ(session.hal().devices().driveState(), protocol::DriveState::kEnabled);
  SimHal& hal = session.hal();
  hal.clock().sleepUntil(hal.clock().nowNs() + 300'000'000);  // no commands for 0.3 s
  EXPECT_EQ(hal.devices().driveState(), protocol::DriveState::kFault);
  EXPECT_EQ(hal.devices().walker().plant().state().force.norm(), 0.0);  // drives stopped
  // The loop wakes up: it reads the drives' fault frames and the supervisor latches SAFE_STOP.
  ASSERT_TRUE(session.step());
  EXPECT_EQ(session.drives().stats().faults, 4u);  // one DriveFault per wheel at the onset
  EXPECT_EQ(session.drives().report().last_fault.faults, protocol::kFaultCommandTimeout);
  EXPECT_EQ(session.output().decision.mode, control::Mode::kSafeStop);
  EXPECT_EQ(session.output().decision.latched, control::Cause::kDriveFault);
  EXPECT_GE(session.loop().counters().skipped_deadlines, 29u);  // the 0.3 s never made up
}

TEST(SimHal, AnInjectedOverrunIsFoundByTheLoopsOwnOverrunPolicy) {
  Rig rig({}, nullptr, nullptr, true);  // compute time counts, as on a real walker
  ASSERT_EQ(rig.open_error, "");
  rig.run(0.5);
  const std::uint64_t before = rig.loop.counters().overruns;
  rig.loop.overrunFor(5);  // loop.overrun_streak = 5
  rig.run(0.05);
  EXPECT_EQ(rig.loop.counters().injected_overruns, 5u);
  // At least the five (a busy machine may add its own), each computing past the period.
  EXPECT_GE(rig.loop.counters().overruns - before, 5u);
  EXPECT_GT(rig.loop.counters().max_compute_ns, rig.loop.periodNs());
  rig.run(0.01);  // the supervisor hears of the fifth at the next cycle
  EXPECT_EQ(rig.cycle->supervisor().health(), control::Cause::kOverruns);
}

TEST(SimHal, InjectedGarbageLosesNoGoodPacketAndIsCounted) {
  sim::DeviceSimParams d;
  d.faults.imu_garbage_probability = 0.01;
  Rig r(d);
  const auto s = r.run(20.0);
  const auto& dev = r.hal.devices().stats();
  const auto& dec = r.imu.decoder();
  EXPECT_GT(dev.imu_garbage_bursts, 50u);
  EXPECT_EQ(s.imu_samples, dev.imu_samples);  // every cycle put on the wire was decoded
  EXPECT_EQ(dec.samples, s.imu_samples);
  EXPECT_GE(dec.frames, 4 * dev.imu_samples);  // time, acceleration, rate, angle packets
  EXPECT_EQ(dec.gaps, 0u);
  EXPECT_EQ(dec.incomplete_samples, 0u);
  EXPECT_GE(dec.resyncs, dev.imu_garbage_bursts / 2);
  EXPECT_GT(dec.skipped_bytes, 0u);
  EXPECT_LE(dec.skipped_bytes, dev.imu_garbage_bytes);
}

TEST(SimHal, DroppedCyclesAreFoundAsGapsFromTheDeviceTimePackets) {
  sim::DeviceSimParams d;
  d.faults.imu_drop_probability = 0.02;
  Rig r(d);
  r.run(10.0);
  const auto& dev = r.hal.devices().stats();
  EXPECT_GT(dev.imu_dropped, 40u);
  // Two drops in a row are one gap of two samples; the gap count is the sample count.
  EXPECT_EQ(r.imu.decoder().gaps, dev.imu_dropped);
}

TEST(SimHal, UdpLossDuplicationAndReorderingAreCountedNotUsed) {
  sim::DeviceSimParams d;
  d.faults.udp_loss_probability = 0.05;
  d.faults.udp_duplicate_probability = 0.05;
  d.faults.udp_reorder_probability = 0.05;
  Rig r(d);
  r.run(10.0);
  const auto& dev = r.hal.devices().stats();
  const auto st = r.speed.stats().total();
  EXPECT_GT(dev.udp_lost, 50u);
  EXPECT_EQ(st.replayed, dev.udp_duplicated);
  EXPECT_GT(st.out_of_order, 0u);
  EXPECT_LE(st.out_of_order, dev.udp_reordered);
  EXPECT_EQ(st.received, st.accepted + st.replayed + st.out_of_order);
}

TEST(SimHal, SignedDatagramsVerifyAndAWrongKeyIsRefused) {
  const HmacSha256 key(std::vector<std::uint8_t>(32, 5));
  const HmacSha256 wrong(std::vector<std::uint8_t>(32, 6));
  Rig good({}, &key, &key);
  good.run(1.0);
  EXPECT_GE(good.speed.stats().total().accepted, 198u);
  Rig bad({}, &key, &wrong);
  bad.run(1.0);
  EXPECT_EQ(bad.speed.stats().total().accepted, 0u);
  EXPECT_GE(bad.speed.stats().total().rejected[static_cast<int>(protocol::DatagramError::kBadHmac)],
            198u);
}

TEST(SimHal, CanErrorRepliesAreCountedByTheSlcanBus) {
  sim::DeviceSimParams d;
  d.faults.can_error_probability = 0.02;
  Rig r(d);
  r.run(10.0);
  const auto& dev = r.hal.devices().stats();
  EXPECT_GT(dev.can_error_replies, 20u);
  EXPECT_EQ(r.bus.stats().error_frames, dev.can_error_replies);
  EXPECT_EQ(dev.commands + dev.heartbeats + dev.can_error_replies, 2000u);
  // The loop asked for the status flags every 100 ms; their bus-error flag repeats what the
  // BELs said and is not counted twice (the equality above).
  EXPECT_GE(r.bus.replies().status_replies, 99u);
  const auto before = r.bus.replies().status_replies;
  ASSERT_EQ(r.bus.requestStatus(), IoStatus::kOk);
  r.hal.clock().sleepUntil(r.hal.clock().nowNs() + 1'000'000);
  r.drives.drain();
  EXPECT_EQ(r.bus.replies().status_replies, before + 1);
}

TEST(SimHal, AStallDeliversTheBacklogAtOnceAndNothingIsLost) {
  sim::DeviceSimParams d;
  d.faults.imu_stall_period_s = 2.0;
  d.faults.imu_stall_s = 0.2;
  Rig r(d);
  const auto s = r.run(5.0);
  EXPECT_EQ(r.hal.devices().stats().imu_stalls, 2u);
  EXPECT_GE(s.max_imu_per_cycle, 60);  // 0.2 s of 400 Hz arriving in one cycle
  EXPECT_EQ(r.imu.decoder().gaps, 0u);
  EXPECT_EQ(s.imu_samples, r.hal.devices().stats().imu_samples);
}

// The soak's faults (SimFaultInjector): each is one event of a known size, and the daemon's
// decoders count exactly that much.
TEST(SimHal, EachInjectedFaultMovesItsCounterByExactlyWhatWasInjected) {
  Rig r;
  r.run(1.0);
  using F = InjectedFault;
  const int small = SimFaultInjector::kSmallBurst;
  const int storm = SimFaultInjector::kStormBurst;
  const auto inject = [&](F f) {
    ASSERT_TRUE(r.hal.faults().start(f, r.hal.clock().nowNs())) << toString(f);
    r.run(1.0);
    EXPECT_FALSE(r.hal.faults().busy(r.hal.clock().nowNs())) << toString(f);
  };
  const auto& dec = r.imu.decoder();
  const auto udp = [&] { return r.speed.stats().total().rejected; };
  const auto bad_crc = static_cast<std::size_t>(protocol::DatagramError::kBadCrc);
  const auto non_finite = static_cast<std::size_t>(protocol::DatagramError::kNonFinite);
  inject(F::kImuChecksumBurst);
  EXPECT_EQ(dec.checksum_errors, static_cast<std::uint64_t>(small));
  inject(F::kImuChecksumStorm);
  EXPECT_EQ(dec.checksum_errors, static_cast<std::uint64_t>(small + storm));
  inject(F::kUdpBadCrc);
  EXPECT_EQ(udp()[bad_crc], static_cast<std::uint64_t>(small));
  inject(F::kUdpNonFinite);
  EXPECT_EQ(udp()[non_finite], 1u);
  inject(F::kCanErrorBurst);
  EXPECT_EQ(r.bus.stats().error_frames, static_cast<std::uint64_t>(small));
  inject(F::kCanErrorStorm);
  EXPECT_EQ(r.bus.stats().error_frames, static_cast<std::uint64_t>(small + storm));
  inject(F::kDriveFaultFrame);
  EXPECT_EQ(r.drives.stats().faults, 1u);
  // Nothing else was touched: the other links stayed clean, every line whole.
  EXPECT_EQ(r.speed.stats().total().rejectedTotal(), static_cast<std::uint64_t>(small + 1));
  EXPECT_EQ(r.bus.stats().malformed, 0u);
  EXPECT_EQ(r.hal.faults().started()[static_cast<std::size_t>(F::kDriveFaultFrame)], 1u);
}

TEST(SimHal, InjectedStallsWithholdDropoutsLoseAndBothEnd) {
  Rig r;
  r.run(1.0);
  using F = InjectedFault;
  const auto& c = r.loop.counters();
  const auto window = [&](F f, double s) {
    const auto imu = c.imu_samples, speed = c.speed_updates, pose = c.pose_updates;
    const auto can = r.bus.stats().rx_frames;
    EXPECT_TRUE(r.hal.faults().start(f, r.hal.clock().nowNs()));
    EXPECT_FALSE(r.hal.faults().start(F::kUdpBadCrc, r.hal.clock().nowNs()));  // one at a time
    r.run(s);
    return std::array<std::uint64_t, 4>{c.imu_samples - imu, c.speed_updates - speed,
                                        c.pose_updates - pose, r.bus.stats().rx_frames - can};
  };
  EXPECT_EQ(window(F::kImuStall, 0.25)[0], 0u);
  r.run(1.0);
  EXPECT_EQ(r.imu.decoder().gaps, 0u);  // the backlog came, nothing lost
  EXPECT_EQ(c.imu_samples, r.hal.devices().stats().imu_samples);
  EXPECT_EQ(window(F::kImuDropout, 0.25)[0], 0u);
  r.run(1.0);
  // What the cycles within the 0.3 s window read: 29 or 30 cycles' 4 samples at 400 Hz.
  EXPECT_GE(r.imu.decoder().gaps, 116u);
  EXPECT_LE(r.imu.decoder().gaps, 120u);
  EXPECT_EQ(r.imu.decoder().checksum_errors, 0u);  // whole packets dropped
  const auto speed = window(F::kSpeedStall, 0.45);
  EXPECT_EQ(speed[1], 0u);
  EXPECT_GE(speed[2], 44u);
  r.run(1.0);
  const auto pose = window(F::kPoseStall, 0.25);
  EXPECT_EQ(pose[2], 0u);
  EXPECT_GE(pose[1], 24u);
  r.run(1.0);
  EXPECT_EQ(window(F::kDriveSilent, 0.25)[3], 0u);
  r.run(0.1);
  const auto can = r.bus.stats().rx_frames;
  r.run(1.0);
  EXPECT_GE(r.bus.stats().rx_frames - can, 100u);  // the adapter speaks again
  EXPECT_EQ(r.bus.stats().malformed, 0u);
  EXPECT_EQ(r.bus.stats().error_frames, 0u);
  EXPECT_EQ(r.speed.stats().total().rejectedTotal(), 0u);
}

TEST(SimHal, TheDeviceHalfOfACycleAllocatesNothing) {
  Rig r;
  r.run(0.5);
  std::array<msg::ImuSample, 64> imu{};
  msg::PatientSpeedSample sp;
  msg::RobotPoseSample pose;
  r.hal.clock().sleepUntil(r.hal.clock().nowNs() + 10'000'000);
  test::AllocationCounter c;
  for (int i = 0; i < 100; ++i) {
    r.imu.read(imu);
    r.speed.read(sp, pose);
    r.drives.drain();
    r.drives.write(Vec4(1, 2, 3, 4), 1, true);
    r.bus.service(r.hal.clock().nowNs());
  }
  EXPECT_EQ(c.count(), 0u);
}

}  // namespace
}  // namespace walker::hal
