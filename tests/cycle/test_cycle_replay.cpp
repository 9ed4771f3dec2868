// The whole-cycle benchmark's replay is the recorded run (tests/harness/cycle_replay.hpp): a
// fresh loop fed the recorded wire chunks publishes, cycle by cycle, byte for byte the same
// telemetry the recording run published, makes exactly the recorded calls on every wire
// (its writes compared too) and sleeps to the recorded deadlines; a changed input byte shows
// in the telemetry; and the replayed wires count every way a replay can go astray.
#include "cycle_replay.hpp"

#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "walker/app/csv_telemetry.hpp"
#include "walker/control/mode.hpp"

namespace walker::replay {
namespace {

const std::string kConfig = std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml";

/// Each benchmark sequence recorded once for the whole test program.
const Recording& recorded(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Recording>> cache;
  auto& r = cache[name];
  if (!r) r = std::make_unique<Recording>(recordSequence(kConfig, benchmarkSequence(name)));
  return *r;
}

/// The modes of the recorded cycles, each change once: IDLE, TRACK, ...
std::vector<control::Mode> modesOf(const Recording& r) {
  std::vector<control::Mode> modes;
  for (const RecordedCycle& c : r.cycles) {
    const auto m = static_cast<control::Mode>(c.record.mode);
    if (modes.empty() || modes.back() != m) modes.push_back(m);
  }
  return modes;
}

/// Replays `r` (its writes compared); the first cycle whose telemetry row, epoch or wire calls
/// differ fails the test, naming the cycle; the adapters' counters must end equal.
void expectFaithfulReplay(const Recording& r) {
  Replay replay(r, WriteCheck::kCompare);
  ASSERT_TRUE(replay.hal().divergence().none())
      << r.name << ": SLCAN handshake: " << replay.hal().divergence().describe();
  while (replay.replayed() < replay.cycles()) {
    const std::size_t k = replay.replayed();
    const cycle::CycleOutput& out = replay.runNextCycle();
    ASSERT_EQ(app::telemetryCsvRow(out.record), app::telemetryCsvRow(r.cycles[k].record))
        << r.name << ": cycle " << k;
    ASSERT_EQ(replay.hal().epoch(), r.cycles[k].epoch) << r.name << ": cycle " << k;
    ASSERT_TRUE(replay.hal().divergence().none())
        << r.name << ": cycle " << k << ": " << replay.hal().divergence().describe();
  }
  const ReplayDivergence& d = replay.hal().finish();
  EXPECT_TRUE(d.none()) << r.name << ": " << d.describe();
  // What the telemetry does not show (a time packet's checksum, a TX ack) the counters do.
  EXPECT_EQ(tallyOf(replay.rig()), r.tally) << r.name;
}

std::uint64_t tallied(const LinkTally& tally, const std::string& name) {
  for (const auto& [n, v] : tally)
    if (n == name) return v;
  ADD_FAILURE() << "no counter " << name;
  return 0;
}

std::string_view text(std::span<const std::uint8_t> bytes) {
  return {reinterpret_cast<const char*>(bytes.data()), bytes.size()};
}

TEST(CycleReplay, TheEllipseReplaysToTheRecordedTelemetryCycleByCycle) {
  const Recording& r = recorded("ellipse");
  EXPECT_EQ(r.cycles.size(), 6000u);
  EXPECT_EQ(modesOf(r), (std::vector<control::Mode>{control::Mode::kIdle, control::Mode::kTrack}));
  expectFaithfulReplay(r);
}

TEST(CycleReplay, TheFallReplaysToTheRecordedTelemetryCycleByCycle) {
  const Recording& r = recorded("fall");
  EXPECT_EQ(r.cycles.size(), 4500u);
  EXPECT_EQ(modesOf(r),
            (std::vector<control::Mode>{control::Mode::kIdle, control::Mode::kTrack,
                                        control::Mode::kFallGuard, control::Mode::kIdle}));
  expectFaithfulReplay(r);
}

TEST(CycleReplay, TheRecordingCarriesTheSlcanHandshakeAndEveryCyclesInputs) {
  const Recording& r = recorded("ellipse");
  // Epoch 0, before the first cycle's sleep: C, S6 (500 kbit/s), O and the adapter's replies.
  const auto [wb, we] = r.callsIn(Wire::kCanWrite, 0);
  ASSERT_EQ(we - wb, 3u);
  EXPECT_EQ(text(r.bytesOf(r.calls[static_cast<std::size_t>(Wire::kCanWrite)][wb])), "C\r");
  EXPECT_EQ(text(r.bytesOf(r.calls[static_cast<std::size_t>(Wire::kCanWrite)][wb + 1])), "S6\r");
  EXPECT_EQ(text(r.bytesOf(r.calls[static_cast<std::size_t>(Wire::kCanWrite)][wb + 2])), "O\r");
  const auto [rb, re] = r.callsIn(Wire::kCanRead, 0);
  EXPECT_EQ(re - rb, 3u);
  EXPECT_EQ(r.cycles.front().epoch, 1u);
  // One epoch per cycle after that, at the loop's 10 ms deadlines, each with IMU bytes,
  // datagrams and (from the second cycle, when the drives have heard the first command) drive
  // frames; the start script's arm and track in the first two cycles.
  ASSERT_EQ(r.epochs.size(), r.cycles.size() + 1);
  for (std::size_t k = 0; k < r.cycles.size(); ++k) {
    const ClockEpoch& e = r.epochs[r.cycles[k].epoch];
    ASSERT_EQ(e.asked_ns, static_cast<std::int64_t>(k) * 10'000'000) << "cycle " << k;
    ASSERT_EQ(e.now_ns, e.asked_ns) << "cycle " << k;
    for (const Wire w : {Wire::kImuRead, Wire::kUdpReceive, Wire::kCanRead}) {
      if (w == Wire::kCanRead && k == 0) continue;
      const auto [b, end] = r.callsIn(w, r.cycles[k].epoch);
      ASSERT_GE(end - b, 2u) << toString(w) << ", cycle " << k;  // data, then "would block"
      ASSERT_TRUE(r.calls[static_cast<std::size_t>(w)][b].result.ok())
          << toString(w) << ", cycle " << k;
    }
  }
  EXPECT_EQ(r.cycles[0].command, control::OperatorCommand::kArm);
  EXPECT_EQ(r.cycles[1].command, control::OperatorCommand::kTrack);
  EXPECT_EQ(r.cycles[2].command, control::OperatorCommand::kNone);
  std::size_t psr_updates = 0;
  for (const RecordedCycle& c : r.cycles)
    psr_updates += c.psr ? 1 : 0;
  EXPECT_GT(psr_updates, 0u);  // the re-estimation's τ, k reach the replay as they reached the run
  // The adapters' counters at the end: every sample decoded, nothing refused, every frame acked.
  std::uint64_t samples = 0;
  for (const RecordedCycle& c : r.cycles)
    samples += c.record.imu_samples;
  EXPECT_EQ(tallied(r.tally, "imu.samples"), samples);
  EXPECT_EQ(tallied(r.tally, "imu.checksum_errors"), 0u);
  EXPECT_EQ(tallied(r.tally, "udp.rejected"), 0u);
  EXPECT_EQ(tallied(r.tally, "slcan.tx_frames"), 2 * r.cycles.size());  // command + heartbeat
  // Each cycle's two acks arrive in the next cycle's drain; the last cycle has none.
  EXPECT_EQ(tallied(r.tally, "slcan.tx_acks"), 2 * r.cycles.size() - 2);
}

TEST(CycleReplay, AChangedImuByteChangesTheReplayedTelemetryOfThatCycle) {
  // The comparison above can fail: one byte of an acceleration packet (0x55 0x51) of cycle
  // 3000 altered, so that its checksum fails, changes that cycle's telemetry and nothing before.
  Recording r = recorded("ellipse");
  constexpr std::size_t kCycle = 3000;
  const auto [b, e] = r.callsIn(Wire::kImuRead, r.cycles[kCycle].epoch);
  const std::span<const std::uint8_t> chunk =
      r.bytesOf(r.calls[static_cast<std::size_t>(Wire::kImuRead)][b]);
  const std::size_t at = text(chunk).find("\x55\x51");
  ASSERT_LT(at + 11, chunk.size());
  r.bytes[r.calls[static_cast<std::size_t>(Wire::kImuRead)][b].offset + at + 4] ^= 0x40;
  Replay replay(r, WriteCheck::kCompare);
  for (std::size_t k = 0; k < kCycle; ++k)
    ASSERT_EQ(app::telemetryCsvRow(replay.runNextCycle().record),
              app::telemetryCsvRow(r.cycles[k].record))
        << "cycle " << k;
  const telemetry::TelemetryRecord& changed = replay.runNextCycle().record;
  EXPECT_NE(app::telemetryCsvRow(changed), app::telemetryCsvRow(r.cycles[kCycle].record));
  EXPECT_EQ(tallied(tallyOf(replay.rig()), "imu.checksum_errors"), 1u);
  EXPECT_TRUE(replay.hal().divergence().none()) << replay.hal().divergence().describe();
}

/// Two epochs by hand: 0 (now 0) a CAN reply and the handshake's write, 1 (asked and now
/// 10 ms) a 3-byte IMU chunk and a "would block".
Recording handMade() {
  Recording r;
  auto call = [&r](Wire w, hal::IoResult result, std::string_view bytes) {
    WireCall c;
    c.result = result;
    c.offset = r.bytes.size();
    c.size = bytes.size();
    r.bytes.insert(r.bytes.end(), bytes.begin(), bytes.end());
    r.calls[static_cast<std::size_t>(w)].push_back(c);
  };
  auto epoch = [&r](std::int64_t t_ns) {
    ClockEpoch e;
    e.asked_ns = e.now_ns = t_ns;
    for (std::size_t w = 0; w < kWireCount; ++w)
      e.first[w] = r.calls[w].size();
    r.epochs.push_back(e);
  };
  epoch(0);
  call(Wire::kCanRead, hal::IoResult::done(1), "\r");
  call(Wire::kCanWrite, hal::IoResult::done(3), "S6\r");
  epoch(10'000'000);
  call(Wire::kImuRead, hal::IoResult::done(3), "\x55\x51\x07");
  call(Wire::kImuRead, hal::IoResult::wouldBlock(), "");
  return r;
}

TEST(CycleReplay, TheReplayedWiresDeliverTheRecordedCallsEpochByEpoch) {
  const Recording r = handMade();
  ReplayHal hal(r, WriteCheck::kCompare);
  RigWires w = hal.wires();
  std::array<std::uint8_t, 16> buf{};
  EXPECT_EQ(w.clock.nowNs(), 0);
  hal::IoResult got = w.can.read(buf);
  ASSERT_TRUE(got.ok());
  EXPECT_EQ(text(std::span<const std::uint8_t>(buf).first(got.bytes)), "\r");
  EXPECT_EQ(w.imu.read(buf).status, hal::IoStatus::kWouldBlock);  // epoch 1's, not yet
  EXPECT_EQ(hal.divergence().unrecorded_calls, 1u);
  const std::string_view s6 = "S6\r";
  EXPECT_EQ(w.can.write(std::span(reinterpret_cast<const std::uint8_t*>(s6.data()), 3)).bytes, 3u);
  EXPECT_EQ(hal.divergence().other_writes, 0u);
  w.clock.sleepUntil(10'000'000);
  EXPECT_EQ(hal.epoch(), 1u);
  EXPECT_EQ(w.clock.nowNs(), 10'000'000);
  got = w.imu.read(buf);
  ASSERT_EQ(got.bytes, 3u);
  EXPECT_EQ(buf[0], 0x55);
  EXPECT_EQ(buf[1], 0x51);
  EXPECT_EQ(w.imu.read(buf).status, hal::IoStatus::kWouldBlock);  // recorded as such
  EXPECT_EQ(hal.finish().unrecorded_calls, 1u);
  EXPECT_EQ(hal.divergence().uncalled, 0u);
  EXPECT_TRUE(hal.divergence().describe().find("1 calls not in the recording") == 0)
      << hal.divergence().describe();
}

TEST(CycleReplay, TheReplayedWiresCountEveryWayAReplayGoesAstray) {
  const Recording r = handMade();
  ReplayHal hal(r, WriteCheck::kCompare);
  RigWires w = hal.wires();
  const std::string_view other = "S8\r";
  w.can.write(std::span(reinterpret_cast<const std::uint8_t*>(other.data()), 3));
  EXPECT_EQ(hal.divergence().other_writes, 1u);
  w.clock.sleepUntil(20'000'000);  // recorded: 10 ms; the CAN reply was never read
  EXPECT_EQ(hal.divergence().other_sleeps, 1u);
  EXPECT_EQ(hal.divergence().uncalled, 1u);
  std::array<std::uint8_t, 2> small{};
  EXPECT_EQ(w.imu.read(small).bytes, 2u);
  EXPECT_EQ(hal.divergence().short_buffers, 1u);
  w.clock.sleepUntil(30'000'000);  // past the end; the "would block" was never called
  EXPECT_EQ(hal.divergence().sleeps_past_end, 1u);
  EXPECT_EQ(hal.divergence().uncalled, 2u);
  EXPECT_EQ(hal.epoch(), 1u);
  std::array<std::uint8_t, 16> buf{};
  EXPECT_EQ(w.imu.read(buf).status, hal::IoStatus::kWouldBlock);
  EXPECT_FALSE(hal.finish().none());
  EXPECT_EQ(hal.divergence().describe(),
            "1 calls not in the recording, 2 recorded calls not made, 1 reads into a smaller "
            "buffer than recorded, 1 writes of other bytes than recorded, 1 sleeps to another "
            "deadline than recorded, 1 sleeps past the recording's end");

  ReplayHal discarding(r, WriteCheck::kDiscard);  // the benchmark's: writes not compared
  discarding.wires().can.write(std::span(reinterpret_cast<const std::uint8_t*>(other.data()), 3));
  EXPECT_EQ(discarding.divergence().other_writes, 0u);
}

TEST(CycleReplay, ASequenceThatCannotStartIsRefusedByName) {
  // Without a fall model the walker refuses to move: nothing to record.
  try {
    recordSequence(kConfig, SequenceSpec{"no-model", {"fall.enabled=false"}, 1.0});
    FAIL() << "recorded a run that never left IDLE";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("sequence no-model: could not start"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(benchmarkSequence("walk"), std::invalid_argument);
}

}  // namespace
}  // namespace walker::replay
