#pragma once
// walkerd's control loop as app::SimSession builds it — WitMotionImu, UdpSpeedSource, SlcanBus
// (+ its open() handshake), DriveLink, the ControlCycle of app::makeCycleSetup and the
// ControlLoop — over whatever wires and clock it is given: the simulated walker's, tapped by
// the recorder (cycle_recording.hpp), or the replayed ones (cycle_replay.hpp). Every product
// class is the real one; only the wires differ.
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "walker/app/control_loop.hpp"
#include "walker/app/walker_config.hpp"
#include "walker/hal/byte_stream.hpp"
#include "walker/hal/clock.hpp"
#include "walker/hal/datagram_channel.hpp"
#include "walker/hal/drive_link.hpp"
#include "walker/hal/slcan_bus.hpp"
#include "walker/hal/udp_speed_source.hpp"
#include "walker/hal/witmotion_imu.hpp"

namespace walker::replay {

/// The host's ends of the walker's wires, and the loop's clock. All must outlive the rig.
struct RigWires {
  hal::Clock& clock;
  hal::ByteStream& imu;       // WitMotion bytes
  hal::DatagramChannel& udp;  // speed and pose datagrams
  hal::ByteStream& can;       // SLCAN
};

class LoopRig {
 public:
  /// Opens the SLCAN adapter (the handshake runs on `wires.clock`); throws std::runtime_error
  /// when it fails, and ConfigError / FallModelError / std::invalid_argument as
  /// app::SimSession does for a configuration that cannot be used.
  LoopRig(const app::WalkerConfig& config, const std::string& config_path, const RigWires& wires);
  LoopRig(const LoopRig&) = delete;  // the loop holds references to the members
  LoopRig& operator=(const LoopRig&) = delete;

  app::ControlLoop& loop() noexcept { return loop_; }
  cycle::ControlCycle& cycle() noexcept { return cycle_; }
  const hal::WitMotionImu& imu() const noexcept { return imu_; }
  const hal::UdpSpeedSource& speed() const noexcept { return speed_; }
  const hal::DriveLink& drives() const noexcept { return drives_; }
  const hal::SlcanBus& bus() const noexcept { return bus_; }

 private:
  hal::WitMotionImu imu_;
  hal::UdpSpeedSource speed_;
  hal::SlcanBus bus_;
  hal::DriveLink drives_;
  cycle::ControlCycle cycle_;
  hal::MonotonicClock timer_;  // the loop's compute-time measurement
  app::ControlLoop loop_;
};

/// The device adapters' and the loop's counters that follow from the wires alone (none of the
/// timing ones), by name: what every link took in, decoded, refused and sent. A recording and
/// its faithful replay end with the same tally.
using LinkTally = std::vector<std::pair<std::string, std::uint64_t>>;
LinkTally tallyOf(LoopRig& rig);

}  // namespace walker::replay
