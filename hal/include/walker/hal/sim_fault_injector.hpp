#pragma once
// Scheduled faults at the simulated HAL's boundary (make soak, docs/soak.md): between the
// simulated devices' wires (sim::DeviceSimulator) and the decoders the daemon runs on a real
// walker (WitMotionImu, UdpSpeedSource, SlcanBus/DriveLink), so every fault reaches the cycle
// as bytes and the daemon's own detection is what is exercised. Unlike walkersim's random wire
// faults (sim::WireFaults, drawn per packet), each fault here is one event started at a known
// time with a known size, so a caller can check that the daemon's counters and modes moved by
// exactly what was injected.
//
// Assumes the simulated IMU stream is packet-aligned (walkersim.faults' IMU garbage off): the
// IMU faults find the WitMotion packets' boundaries by counting 11-byte packets from the start.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "walker/protocol/authenticator.hpp"
#include "walker/protocol/slcan.hpp"

namespace walker::sim {
class DeviceSimulator;
}

namespace walker::hal {

enum class InjectedFault : std::uint8_t {
  kImuStall,          // the IMU link holds its bytes for kStallS, then delivers the backlog
  kImuDropout,        // the IMU's packets of kStallS are lost on the wire
  kImuChecksumBurst,  // kSmallBurst WitMotion packets with a wrong checksum (below a storm)
  kImuChecksumStorm,  // kStormBurst of them, within 0.1 s
  kUdpBadCrc,         // kSmallBurst datagrams with a flipped payload byte (bad CRC)
  kUdpNonFinite,      // one patient-speed datagram carrying a NaN, correctly signed
  kSpeedStall,        // no patient-speed datagram for kSpeedStallS
  kPoseStall,         // no camera pose datagram for kStallS
  kDriveSilent,       // the drives' adapter sends nothing for kStallS (whole SLCAN lines)
  kDriveFaultFrame,   // one DriveFault frame (wheel 1, over-temperature) on the bus
  kCanErrorBurst,     // kSmallBurst error replies (BEL) from the adapter
  kCanErrorStorm,     // kStormBurst of them at once
  kPoseJump,          // the camera's pose kPoseJumpM off for kStallS (a tracker that jumped)
};
inline constexpr std::size_t kInjectedFaultCount = 13;
/// "imu_stall", "imu_dropout", … (the names in the soak's report).
const char* toString(InjectedFault f) noexcept;

class SimFaultInjector {
 public:
  static constexpr double kStallS = 0.3;       // longer than every default input timeout
  static constexpr double kPoseJumpM = 0.5;    // issue 22's jump: far beyond the plausible
  static constexpr double kSpeedStallS = 0.5;  // the IR speed's timeout is 0.2 s
  static constexpr int kSmallBurst = 3;        // far below supervisor.crc_storm_errors (20)
  static constexpr int kStormBurst = 25;       // above it

  /// `auth` signs re-encoded datagrams as the simulated sensors do (nullptr: unsigned).
  explicit SimFaultInjector(const protocol::MessageAuthenticator* auth) noexcept : auth_(auth) {}

  /// Starts `f` at `now_ns`. False (nothing injected) while the previous fault is still going.
  bool start(InjectedFault f, std::int64_t now_ns) noexcept;
  /// A fault is still being injected (its window open or bytes still to corrupt or send).
  bool busy(std::int64_t now_ns) const noexcept;
  /// How many of each kind were started.
  const std::array<std::uint64_t, kInjectedFaultCount>& started() const noexcept {
    return started_;
  }

  // The simulated HAL's reads, through the fault of the moment.
  std::size_t readImu(sim::DeviceSimulator& d, std::span<std::uint8_t> into) noexcept;
  std::size_t readCan(sim::DeviceSimulator& d, std::span<std::uint8_t> into) noexcept;
  std::size_t takeDatagram(sim::DeviceSimulator& d, std::span<std::uint8_t> into) noexcept;

 private:
  bool windowOpen(InjectedFault f, std::int64_t now_ns) const noexcept {
    return kind_ == f && now_ns >= start_ns_ && now_ns < end_ns_;
  }
  bool corruptDatagram(std::span<std::uint8_t> bytes) noexcept;

  const protocol::MessageAuthenticator* auth_;
  InjectedFault kind_ = InjectedFault::kImuStall;
  bool any_ = false;
  std::int64_t start_ns_ = 0;
  std::int64_t end_ns_ = 0;
  int to_corrupt_ = 0;  // IMU packets or datagrams still to corrupt
  std::array<std::uint64_t, kInjectedFaultCount> started_{};

  std::uint64_t imu_offset_ = 0;  // bytes read from the IMU so far: 11 per WitMotion packet
  bool imu_dropping_ = false;     // dropping whole packets

  std::array<char, 2 * protocol::kSlcanMaxLine> can_inject_{};  // lines to slip in
  std::size_t can_inject_size_ = 0;
  std::size_t can_inject_pos_ = 0;
  bool can_line_start_ = true;  // the adapter's last byte ended a line (CR or BEL)
  bool can_dropping_ = false;   // dropping whole lines
  int bells_to_send_ = 0;
};

}  // namespace walker::hal
