#pragma once
// The wheel-bus messages between walkerd and the four drives, exactly as config/walker.dbc
// describes them (tests/protocol/test_wheel_frames.cpp reads the DBC and checks every signal;
// tests/cli checks them against canmatrix, a DBC reader nobody here wrote). All signals are
// little-endian (Intel, "@1" in DBC), standard 11-bit identifiers; the lower identifier wins
// arbitration, so a drive fault outranks everything and the command outranks feedback.
//
//   0x080 DriveFault      drives → walkerd, on a fault's onset     DLC 2
//   0x100 WheelCommand    walkerd → drives, every control cycle     DLC 8
//   0x101 Heartbeat       walkerd → drives, every control cycle     DLC 3
//   0x180 DriveFeedback   drives → walkerd, every drive cycle       DLC 8
//   0x181 DriveStatus     drives → walkerd, every drive cycle       DLC 4
#include <cstdint>

#include "walker/model/types.hpp"
#include "walker/protocol/can_frame.hpp"

namespace walker::protocol {

inline constexpr std::uint32_t kDriveFaultId = 0x080;
inline constexpr std::uint32_t kWheelCommandId = 0x100;
inline constexpr std::uint32_t kHeartbeatId = 0x101;
inline constexpr std::uint32_t kDriveFeedbackId = 0x180;
inline constexpr std::uint32_t kDriveStatusId = 0x181;

inline constexpr double kForceScaleN = 0.01;       // WheelCommand: N per bit, int16 (±327.67 N)
inline constexpr double kWheelSpeedScale = 0.001;  // DriveFeedback: m/s per bit, int16

/// Four wheel forces f1..f4 (N), int16 little-endian at bytes 0, 2, 4, 6.
struct WheelCommandFrame {
  Vec4 force_n = Vec4::Zero();
};

/// The daemon's heartbeat. The drives zero their force when it stops or `enable` is false.
struct HeartbeatFrame {
  std::uint8_t counter = 0;  // +1 per frame, wraps; a drive sees a stuck or skipping daemon
  std::uint8_t mode = 0;     // control::Mode
  bool enable = false;       // force output allowed
};

/// Rim speed of each wheel along its drive axis (m/s).
struct DriveFeedbackFrame {
  Vec4 wheel_speed_mps = Vec4::Zero();
};

enum class DriveState : std::uint8_t { kDisabled = 0, kEnabled = 1, kFault = 2 };

/// Fault bits of DriveStatus and DriveFault.
enum DriveFaultBits : std::uint8_t {
  kFaultOvercurrent = 0x01,
  kFaultOvertemperature = 0x02,
  kFaultEncoder = 0x04,
  kFaultUndervoltage = 0x08,
  kFaultCommandTimeout = 0x10,  // no heartbeat/command within the drives' timeout
};

struct DriveStatusFrame {
  std::uint8_t counter = 0;
  DriveState state = DriveState::kDisabled;
  std::uint8_t faults = 0;        // DriveFaultBits, any wheel
  std::uint8_t fault_wheels = 0;  // bit i − 1: wheel i has a fault
};

struct DriveFaultFrame {
  std::uint8_t wheel = 0;  // 1..4
  std::uint8_t faults = 0;
};

enum class FrameError : std::uint8_t {
  kOk = 0,
  kWrongId,      // not this message (or extended / remote)
  kWrongLength,  // DLC differs from the DBC
  kBadValue,     // a field out of its defined range (unknown state, wheel 0)
  kNonFinite,    // encode only: a NaN or infinity cannot be sent
};
const char* toString(FrameError e) noexcept;

/// Forces saturate at ±327.67 N (the int16 range); `saturated` says whether any did.
FrameError encode(const WheelCommandFrame& m, CanFrame& out, bool* saturated = nullptr) noexcept;
FrameError encode(const HeartbeatFrame& m, CanFrame& out) noexcept;
FrameError encode(const DriveFeedbackFrame& m, CanFrame& out) noexcept;
FrameError encode(const DriveStatusFrame& m, CanFrame& out) noexcept;
FrameError encode(const DriveFaultFrame& m, CanFrame& out) noexcept;

FrameError decode(const CanFrame& f, WheelCommandFrame& out) noexcept;
FrameError decode(const CanFrame& f, HeartbeatFrame& out) noexcept;
FrameError decode(const CanFrame& f, DriveFeedbackFrame& out) noexcept;
FrameError decode(const CanFrame& f, DriveStatusFrame& out) noexcept;
FrameError decode(const CanFrame& f, DriveFaultFrame& out) noexcept;

}  // namespace walker::protocol
