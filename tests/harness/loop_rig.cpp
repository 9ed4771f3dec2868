#include "loop_rig.hpp"

#include <stdexcept>

#include "walker/app/cycle_setup.hpp"
#include "walker/app/hal_config.hpp"

namespace walker::replay {

namespace {
app::LoopOptions loopOptions(const app::WalkerConfig& config) {
  app::LoopOptions o;
  o.rate_hz = config.loop.rate_hz;
  // A recorded (virtual) clock: the machine's speed must not change what the loop does, or a
  // replay on a busy machine would not be the recorded run.
  o.compute_overruns = false;
  return o;
}
}  // namespace

LoopRig::LoopRig(const app::WalkerConfig& config, const std::string& config_path,
                 const RigWires& wires)
    : imu_(wires.imu, wires.clock, app::witMotionConfig(config.hal.imu)),
      speed_(wires.udp, wires.clock,
             app::udpOptions(config.hal.udp, app::simulatedUdpAuthenticator(config.hal.udp))),
      bus_(wires.can, hal::SlcanSettings{}),
      drives_(bus_, wires.clock),
      cycle_(app::makeCycleSetup(config, config_path)),
      loop_(app::LoopDevices{wires.clock, imu_, speed_, drives_}, cycle_, timer_,
            loopOptions(config)) {
  if (const std::string e = bus_.open(wires.clock); !e.empty())
    throw std::runtime_error("SLCAN adapter: " + e);
}

LinkTally tallyOf(LoopRig& rig) {
  const protocol::WitMotionCounters& imu = rig.imu().decoder();
  const hal::ImuLinkStats& imu_link = rig.imu().link();
  const hal::UdpRoleStats udp = rig.speed().stats().total();
  const hal::DriveLinkStats& drives = rig.drives().stats();
  const hal::WheelBusStats& bus = rig.bus().stats();
  const hal::SlcanReplyStats& replies = rig.bus().replies();
  const app::LoopCounters& loop = rig.loop().counters();
  return {{"imu.bytes", imu.bytes},
          {"imu.frames", imu.frames},
          {"imu.checksum_errors", imu.checksum_errors},
          {"imu.resyncs", imu.resyncs},
          {"imu.skipped_bytes", imu.skipped_bytes},
          {"imu.ignored_frames", imu.ignored_frames},
          {"imu.samples", imu.samples},
          {"imu.incomplete_samples", imu.incomplete_samples},
          {"imu.gaps", imu.gaps},
          {"imu.reads", imu_link.reads},
          {"imu.budget_exhausted", imu_link.budget_exhausted},
          {"udp.received", udp.received},
          {"udp.accepted", udp.accepted},
          {"udp.rejected", udp.rejectedTotal()},
          {"drives.commands", drives.commands},
          {"drives.send_failures", drives.send_failures},
          {"drives.feedback", drives.feedback},
          {"drives.status", drives.status},
          {"drives.faults", drives.faults},
          {"drives.bad_frames", drives.bad_frames},
          {"drives.foreign_frames", drives.foreign_frames},
          {"drives.status_counter_gaps", drives.status_counter_gaps},
          {"slcan.tx_frames", bus.tx_frames},
          {"slcan.tx_dropped", bus.tx_dropped},
          {"slcan.rx_frames", bus.rx_frames},
          {"slcan.error_frames", bus.error_frames},
          {"slcan.malformed", bus.malformed},
          {"slcan.ok_replies", replies.ok},
          {"slcan.tx_acks", replies.tx_acks},
          {"loop.cycles", loop.cycles},
          {"loop.imu_samples", loop.imu_samples},
          {"loop.imu_out_of_order", loop.imu_out_of_order},
          {"loop.speed_updates", loop.speed_updates},
          {"loop.pose_updates", loop.pose_updates},
          {"loop.write_failures", loop.write_failures}};
}

}  // namespace walker::replay
