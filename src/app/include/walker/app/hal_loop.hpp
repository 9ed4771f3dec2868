#pragma once
// The device half of walkerd's control cycle (SPEC §2) over the HAL interfaces, on absolute
// deadlines: 1. drain the IMU, 2. drain the speed/pose datagrams, 3. drain the drives' frames,
// then (optionally) a wheel controller on the newest camera pose, and 7. write the force
// command + heartbeat. It is the test client of the HAL and of walkersim (`walkerctl
// hal-check`, tests/hal); walkerd's loop adds the predictors and the supervisor between the
// steps. A cycle allocates nothing; the per-cycle numbers go to the optional observer.
#include <array>
#include <cstdint>
#include <functional>

#include "walker/control/wheel_controller.hpp"
#include "walker/hal/clock.hpp"
#include "walker/hal/drive_link.hpp"
#include "walker/hal/imu_source.hpp"
#include "walker/hal/speed_source.hpp"
#include "walker/path/path.hpp"

namespace walker::app {

struct HalLoopDevices {
  hal::Clock& clock;
  hal::ImuSource& imu;
  hal::SpeedSource& speed;
  hal::DriveLink& drives;
};

struct HalLoopStats {
  long cycles = 0;
  std::uint64_t imu_samples = 0;
  int max_imu_per_cycle = 0;
  std::uint64_t imu_out_of_order = 0;  // a sample stamped earlier than the one before it
  std::uint64_t speed_updates = 0;
  std::uint64_t pose_updates = 0;
  std::uint64_t drive_frames = 0;
  std::uint64_t write_failures = 0;
  long late_cycles = 0;  // started more than one period after their deadline
  std::int64_t max_lateness_ns = 0;
  double settle_s = 2.0;
  double rms_position_error_m = 0.0;  // measured (camera) pose vs path, after settle_s
  long error_samples = 0;
};

/// Called after every cycle with the cycle's IMU samples (tests check them).
using HalLoopObserver = std::function<void(std::span<const msg::ImuSample>)>;

class HalLoop {
 public:
  static constexpr std::size_t kMaxImuPerCycle = 64;

  /// Without a controller the command is zero force with `enable` off (drives idle, heartbeat
  /// alive). With one, it tracks `path` (required then) with `enable` on.
  HalLoop(const HalLoopDevices& devices, double rate_hz,
          control::WheelController* controller = nullptr, const path::Path* path = nullptr);

  HalLoopStats run(double seconds, const HalLoopObserver& observer = {});

 private:
  HalLoopDevices d_;
  std::int64_t period_ns_;
  control::WheelController* controller_;
  const path::Path* path_;
  std::array<msg::ImuSample, kMaxImuPerCycle> imu_{};
};

}  // namespace walker::app
