#pragma once
// The walker's wheel-bus protocol (config/walker.dbc) over any WheelBus: what the loop does in
// SPEC §2 step 3 (drain the drives' feedback, status and fault frames) and step 7 (write the
// force command and the heartbeat). Allocation-free; frames of other nodes are counted and
// ignored; a frame with a known identifier that does not decode is counted, never used.
#include <cstdint>

#include "walker/hal/clock.hpp"
#include "walker/hal/wheel_bus.hpp"
#include "walker/protocol/wheel_frames.hpp"

namespace walker::hal {

struct DriveReport {
  Vec4 wheel_speed_mps = Vec4::Zero();
  std::int64_t feedback_t_ns = -1;  // receipt time of the newest DriveFeedback; −1 = never
  protocol::DriveStatusFrame status;
  std::int64_t status_t_ns = -1;
  protocol::DriveFaultFrame last_fault;
  std::int64_t fault_t_ns = -1;
};

struct DriveLinkStats {
  std::uint64_t commands = 0;       // command + heartbeat pairs handed to the bus
  std::uint64_t send_failures = 0;  // either frame of a pair was not accepted
  std::uint64_t saturated = 0;      // a force beyond the command's int16 range was clipped
  std::uint64_t refused = 0;        // a non-finite force: nothing sent for that cycle
  std::uint64_t feedback = 0;
  std::uint64_t status = 0;
  std::uint64_t faults = 0;               // DriveFault frames
  std::uint64_t bad_frames = 0;           // a known identifier with the wrong length or a bad value
  std::uint64_t foreign_frames = 0;       // identifiers that are not ours
  std::uint64_t status_counter_gaps = 0;  // DriveStatus counters that skipped
};

class DriveLink {
 public:
  static constexpr int kMaxFramesPerCall = 64;

  DriveLink(WheelBus& bus, Clock& clock) noexcept : bus_(bus), clock_(clock) {}
  DriveLink(const DriveLink&) = delete;
  DriveLink& operator=(const DriveLink&) = delete;

  /// Receives up to kMaxFramesPerCall frames; returns how many were the drives'.
  int drain() noexcept;
  /// Sends the force command, then the heartbeat (counter + 1). A non-finite force sends
  /// nothing (the drives' command timeout then stops them) and returns kError.
  IoStatus write(const Vec4& force_n, std::uint8_t mode, bool enable) noexcept;

  const DriveReport& report() const noexcept { return report_; }
  const DriveLinkStats& stats() const noexcept { return stats_; }
  WheelBus& bus() noexcept { return bus_; }
  const WheelBus& bus() const noexcept { return bus_; }

 private:
  WheelBus& bus_;
  Clock& clock_;
  std::uint8_t heartbeat_counter_ = 0;
  bool have_status_counter_ = false;
  std::uint8_t status_counter_ = 0;
  DriveReport report_;
  DriveLinkStats stats_;
};

}  // namespace walker::hal
