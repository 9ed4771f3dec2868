#pragma once
// A recorded run (cycle_recording.hpp) played back to a fresh control loop: the IMU's and the
// SLCAN adapter's byte streams hand out the recorded read() chunks, the datagram channel the
// recorded datagrams, all epoch by epoch; the clock's sleepUntil() moves to the next recorded
// epoch (and its now), so the chunks of cycle k are the ones cycle k read when it was recorded.
// Writes are accepted and discarded (the replies the adapter sent back, the SLCAN TX acks, are
// in the recorded reads already), or compared with the recorded ones.
//
// The loop over it is the product's own (replay::LoopRig): WitMotionImu, UdpSpeedSource,
// SlcanBus, DriveLink, ControlCycle, ControlLoop. What the replay costs on top — a virtual
// call, two indices and a memcpy per chunk — is what the simulated HAL costs too, and less than
// the read() system calls of real devices, which a replay does not make.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "cycle_recording.hpp"
#include "loop_rig.hpp"

namespace walker::replay {

/// How a replay went astray of its recording; all zero for a faithful replay.
struct ReplayDivergence {
  std::uint64_t unrecorded_calls = 0;  // calls the recording has no entry for in their epoch
  std::uint64_t uncalled = 0;          // recorded calls the replay did not make
  std::uint64_t short_buffers = 0;     // a read into less room than the recorded bytes
  std::uint64_t other_writes = 0;      // (compared) a write of other bytes than recorded
  std::uint64_t other_sleeps = 0;      // a sleep to another deadline than recorded
  std::uint64_t sleeps_past_end = 0;   // a sleep beyond the recording's last epoch
  bool none() const noexcept;
  /// "" when none, else each non-zero count named.
  std::string describe() const;
};

enum class WriteCheck : std::uint8_t { kDiscard, kCompare };

class ReplayHal {
 public:
  /// `r` must outlive the replay.
  ReplayHal(const Recording& r, WriteCheck writes);
  ReplayHal(const ReplayHal&) = delete;  // the wires are handed out by reference
  ReplayHal& operator=(const ReplayHal&) = delete;

  RigWires wires() noexcept { return RigWires{clock_, imu_, udp_, can_}; }
  /// The recorded epoch the replay is in.
  std::size_t epoch() const noexcept { return epoch_; }
  const ReplayDivergence& divergence() const noexcept { return divergence_; }
  /// The end of the replay: what the current epoch has left uncalled counts too.
  const ReplayDivergence& finish() noexcept;

 private:
  class Stream final : public hal::ByteStream {
   public:
    Stream(ReplayHal& hal, Wire reads, Wire writes) noexcept
        : hal_(hal), reads_(reads), writes_(writes) {}
    hal::IoResult read(std::span<std::uint8_t> into) noexcept override;
    hal::IoResult write(std::span<const std::uint8_t> bytes) noexcept override;
    hal::DeviceState state() const noexcept override { return hal::DeviceState::kOpen; }

   private:
    ReplayHal& hal_;
    Wire reads_, writes_;
  };
  class Datagrams final : public hal::DatagramChannel {
   public:
    explicit Datagrams(ReplayHal& hal) noexcept : hal_(hal) {}
    hal::IoResult receive(std::span<std::uint8_t> into,
                          hal::ReceivedDatagram& meta) noexcept override;

   private:
    ReplayHal& hal_;
  };
  class ReplayClock final : public hal::Clock {
   public:
    explicit ReplayClock(ReplayHal& hal) noexcept : hal_(hal) {}
    std::int64_t nowNs() noexcept override { return hal_.now_ns_; }
    void sleepUntil(std::int64_t deadline_ns) noexcept override { hal_.advance(deadline_ns); }

   private:
    ReplayHal& hal_;
  };

  /// The next recorded call on `w` in this epoch; nullptr (counted) when there is none.
  const WireCall* next(Wire w) noexcept;
  /// Copies a recorded read's bytes into `into`; a smaller buffer takes what fits (counted).
  hal::IoResult deliver(const WireCall& c, std::span<std::uint8_t> into) noexcept;
  void enter(std::size_t epoch) noexcept;
  void advance(std::int64_t asked_ns) noexcept;
  void countUncalled() noexcept;

  const Recording& r_;
  WriteCheck writes_;
  std::size_t epoch_ = 0;
  std::int64_t now_ns_ = 0;
  std::array<std::size_t, kWireCount> pos_{};  // the next call of each wire
  std::array<std::size_t, kWireCount> end_{};  // the end of the epoch's calls
  ReplayDivergence divergence_;
  ReplayClock clock_{*this};
  Stream imu_{*this, Wire::kImuRead, Wire::kImuWrite};
  Datagrams udp_{*this};
  Stream can_{*this, Wire::kCanRead, Wire::kCanWrite};
};

/// A fresh loop over a replayed recording; the SLCAN handshake replays in the constructor
/// (throws std::runtime_error when it fails, as LoopRig does).
class Replay {
 public:
  Replay(const Recording& r, WriteCheck writes);

  /// The recorded cycles, and how many have been replayed.
  std::size_t cycles() const noexcept { return r_.cycles.size(); }
  std::size_t replayed() const noexcept { return next_; }
  /// Replays the next recorded cycle: ControlLoop::runCycle() with its recorded operator
  /// command and PSR parameters. Only while replayed() < cycles().
  const cycle::CycleOutput& runNextCycle() noexcept {
    const RecordedCycle& c = r_.cycles[next_++];
    return rig_.loop().runCycle(c.command, c.psr ? &*c.psr : nullptr);
  }

  ReplayHal& hal() noexcept { return hal_; }
  LoopRig& rig() noexcept { return rig_; }

 private:
  const Recording& r_;
  ReplayHal hal_;
  LoopRig rig_;
  std::size_t next_ = 0;
};

}  // namespace walker::replay
