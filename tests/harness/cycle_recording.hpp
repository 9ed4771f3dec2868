#pragma once
// A closed-loop run of walkerd's loop on the simulated walker, recorded at the host's side of
// each wire: exactly what every read(), receive() and write() of the product's device adapters
// moved, what the clock said, the deadline of every cycle, the operator command it was given
// and the PSR parameters the re-estimation handed it. Thin tee wrappers around hal::SimHal's
// streams do the recording (no product class is changed); cycle_replay.hpp plays it back to a
// fresh loop, so the whole cycle can be timed (bench/bench_cycle.cpp) on inputs that are the
// same every run and free of the simulator's cost.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "loop_rig.hpp"
#include "walker/app/walker_config.hpp"
#include "walker/control/supervisor.hpp"
#include "walker/hal/datagram_channel.hpp"
#include "walker/hal/io_result.hpp"
#include "walker/predict/psr_velocity_predictor.hpp"
#include "walker/telemetry/telemetry_record.hpp"

namespace walker::replay {

/// The host's side of the wires, one call sequence each.
enum class Wire : std::uint8_t { kImuRead, kImuWrite, kUdpReceive, kCanRead, kCanWrite };
inline constexpr std::size_t kWireCount = 5;
const char* toString(Wire w) noexcept;

/// One call on a wire and what it returned. Its bytes, Recording::bytes[offset, offset + size),
/// are what a read or receive delivered, or what the host handed a write.
struct WireCall {
  hal::IoResult result;
  std::size_t offset = 0;
  std::size_t size = 0;
  hal::ReceivedDatagram meta;  // receive() only
};

/// The run between two Clock::sleepUntil() calls (epoch 0: from the start to the first sleep,
/// the SLCAN handshake). The simulated clock stands still within an epoch; the recorder
/// refuses a run where it does not.
struct ClockEpoch {
  std::int64_t asked_ns = 0;                    // the deadline the sleep that began it asked for
  std::int64_t now_ns = 0;                      // Clock::nowNs() throughout
  std::array<std::size_t, kWireCount> first{};  // its first call on each wire
};

struct RecordedCycle {
  std::size_t epoch = 0;  // the epoch its sleep began
  control::OperatorCommand command = control::OperatorCommand::kNone;
  std::optional<predict::PsrParameters> psr;  // new τ, k handed to the cycle
  telemetry::TelemetryRecord record;          // what the cycle published
};

/// What to record: the configuration file plus "key=value" overrides, armed and sent to TRACK
/// as app::SimSession's start script does, for `seconds` of simulated time.
struct SequenceSpec {
  std::string name;
  std::vector<std::string> overrides;
  double seconds = 0.0;
};

struct Recording {
  std::string name;
  app::WalkerConfig config;  // the rig was built from it (with config_path for relative files)
  std::string config_path;
  std::vector<std::uint8_t> bytes;
  std::array<std::vector<WireCall>, kWireCount> calls;
  std::vector<ClockEpoch> epochs;
  std::vector<RecordedCycle> cycles;
  LinkTally tally;  // the adapters' counters at the end of the run

  /// The calls on `w` in epoch `e`: [first, second).
  std::pair<std::size_t, std::size_t> callsIn(Wire w, std::size_t e) const noexcept;
  /// The bytes a call moved.
  std::span<const std::uint8_t> bytesOf(const WireCall& c) const noexcept {
    return std::span<const std::uint8_t>(bytes).subspan(c.offset, c.size);
  }
};

/// Runs the sequence and records it. Throws std::runtime_error naming the sequence when it
/// cannot start (the start command refused), when the simulation fails, or when the simulated
/// clock moved within a cycle (a replay could not reproduce that); configuration errors as
/// app::loadConfig does.
Recording recordSequence(const std::string& config_path, const SequenceSpec& spec);

/// The whole-cycle benchmark's sequences (issue 11), on config/walkerd.toml with the MPC in
/// TRACK: "ellipse" (the elliptic path, no incoordination; 60 s) and "fall" (the fall
/// scenario's speed incoordination, seed 2: TRACK, FALL_GUARD from 41.5 s, IDLE from 44.3 s;
/// recorded to 45 s, so that idle cycles do not dilute the figures).
std::vector<SequenceSpec> benchmarkSequences();
/// One of them by name; throws std::invalid_argument for another name.
SequenceSpec benchmarkSequence(const std::string& name);

}  // namespace walker::replay
