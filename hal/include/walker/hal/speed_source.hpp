#pragma once
// Where the loop's patient speed (IR) and robot pose/velocity (camera) come from (SPEC §2
// step 2): read once per cycle; the newest of each is what the loop uses. Two kinds: the
// in-process source that drains a channel in the cycle itself (UdpSpeedSource: the simulated
// walker, deterministic), and the receiver thread that keeps the network out of the loop
// (UdpReceiver: walkerd on real devices, docs/daemon.md).
#include "walker/hal/speed_datagram_filter.hpp"
#include "walker/msg/messages.hpp"

namespace walker::hal {

struct SpeedUpdate {
  bool patient_speed = false;  // `speed` was overwritten with a newer sample
  bool robot_pose = false;     // `pose` was overwritten with a newer sample
};

class SpeedSource {
 public:
  virtual ~SpeedSource() = default;
  /// Leaves the newest sample of each kind that arrived since the last call in the arguments
  /// (untouched when none came). Never blocks, never allocates.
  virtual SpeedUpdate read(msg::PatientSpeedSample& speed, msg::RobotPoseSample& pose) noexcept = 0;
  /// The counters as of the last read() (read them on the thread that calls read()).
  virtual const UdpSpeedStats& stats() const noexcept = 0;
  /// False only when built without an authenticator (hal.udp.authentication = "none").
  virtual bool authenticated() const noexcept = 0;
};

}  // namespace walker::hal
