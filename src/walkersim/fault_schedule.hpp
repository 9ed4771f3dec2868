#pragma once
// walkersim's run-time fault schedule (docs/walkersim.md, "Faults at a known instant"): faults
// switched on (and off) at given times, on the real wires, each switch logged with its
// CLOCK_MONOTONIC time so that a test can measure walkerd's reaction from that instant.
//
//   KIND@T[+D][=V]     at T s (from the start with --fault, from the line's arrival on stdin
//                      with --fault-stdin), for D s (omitted: for good), with the value V
//
// e.g. imu_stall@2+0.5, imu_checksum@2+1=0.5, udp_mute@0+1=pose, can_flags@1+2=0x20,
// udp_pose_jump@0+0.01=0.5 (one pose datagram 0.5 m off), imu_time_jump@0=-5000.
#include <cstdint>
#include <string>
#include <vector>

#include "walker/sim/device_simulator.hpp"

namespace walker::walkersim {

enum class FaultKind : std::uint8_t {
  kImuUnplug,     // the IMU pty is closed (a USB adapter pulled), a new one made after D
  kImuStall,      // the IMU link goes silent for D, then delivers its backlog
  kImuGarbage,    // V = probability per IMU cycle of 1–16 random bytes
  kImuChecksum,   // V = probability per IMU cycle of a wrong checksum
  kImuTimeJump,   // V = ms added to the device time of the 0x50 packets
  kUdpMute,       // V = speed | pose | both: those datagrams are not sent
  kUdpNan,        // V = speed | pose | both: those datagrams carry a NaN velocity
  kUdpDuplicate,  // V = probability that a datagram is sent twice (a replay)
  kUdpSeqJump,    // V = added to the sequence numbers (a sender whose clock jumped)
  kUdpPoseJump,   // V = metres added to the camera pose's x (a tracker that jumped)
  kUdpPoseTurn,   // V = degrees added to the camera pose's heading
  kCanSilent,     // the drives stop answering
  kCanBusOff,     // the adapter is off the bus: frames refused with BEL, none received
  kCanFlags,      // V = SLCAN status flags reported by F (0x20 error-passive, 0x08 overrun …)
  kCanError,      // V = probability that a frame from the host is refused with BEL
  kCanFreeze,     // DriveFeedback repeats the wheel speeds of the onset while the plant moves on
};

struct FaultEvent {
  std::int64_t at_ns = 0;  // on walkersim's clock (since its start)
  FaultKind kind = FaultKind::kImuStall;
  bool on = true;
  double value = 0.0;
  std::int64_t duration_ns = -1;  // −1: for good
  std::string spec;               // as given, for the log
};

/// Parses one KIND@T[+D][=V]; `now_ns` is added to T. "" or the error naming what is wrong.
std::string parseFault(const std::string& spec, std::int64_t now_ns, std::vector<FaultEvent>& out);

/// Applies a switch to the wire faults (all kinds but the unplug, which the pty owner does).
/// Returns false for a kind it does not handle.
bool applyFault(const FaultEvent& e, sim::WireFaults& faults, sim::DeviceSimulator& devices);

const char* toString(FaultKind k) noexcept;

}  // namespace walker::walkersim
