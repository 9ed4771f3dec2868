#pragma once
// Where the loop's patient speed (IR) and robot pose/velocity (camera) come from (SPEC §2
// step 2): drained once per cycle; the newest of each is what the loop uses.
#include "walker/msg/messages.hpp"

namespace walker::hal {

struct SpeedUpdate {
  bool patient_speed = false;  // `speed` was overwritten with a newer sample
  bool robot_pose = false;     // `pose` was overwritten with a newer sample
};

class SpeedSource {
 public:
  virtual ~SpeedSource() = default;
  /// Drains what arrived since the last call and leaves the newest sample of each kind in the
  /// arguments (untouched when none came). Never blocks, never allocates.
  virtual SpeedUpdate read(msg::PatientSpeedSample& speed, msg::RobotPoseSample& pose) noexcept = 0;
};

}  // namespace walker::hal
