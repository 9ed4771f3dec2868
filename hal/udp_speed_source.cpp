#include "walker/hal/udp_speed_source.hpp"

#include <utility>

namespace walker::hal {

void storeSample(const protocol::SpeedDatagram& d, std::int64_t now_ns,
                 msg::PatientSpeedSample& speed, msg::RobotPoseSample& pose,
                 SpeedUpdate& update) noexcept {
  if (d.type == protocol::DatagramType::kPatientSpeed) {
    speed.t_ns = now_ns;
    speed.velocity = d.velocity;
    update.patient_speed = true;
  } else {
    pose.t_ns = now_ns;
    pose.pose = d.pose;
    pose.velocity = d.velocity;
    update.robot_pose = true;
  }
}

UdpSpeedSource::UdpSpeedSource(DatagramChannel& channel, Clock& clock, UdpSpeedOptions options)
    : channel_(channel), clock_(clock), filter_(std::move(options)) {}

SpeedUpdate UdpSpeedSource::read(msg::PatientSpeedSample& speed,
                                 msg::RobotPoseSample& pose) noexcept {
  SpeedUpdate update;
  for (int i = 0; i < kMaxPerCall; ++i) {
    ReceivedDatagram meta;
    const IoResult r = channel_.receive(buffer_, meta);
    if (r.status == IoStatus::kWouldBlock) break;
    if (!r.ok()) {
      filter_.channelError();
      break;
    }
    const std::size_t size = meta.truncated ? buffer_.size() + 1 : r.bytes;
    protocol::SpeedDatagram d;
    const std::int64_t now = clock_.nowNs();
    if (filter_.accept(std::span<const std::uint8_t>(buffer_).first(r.bytes), size, meta.from,
                       SocketRoles::any(), now, d))
      storeSample(d, now, speed, pose, update);
  }
  return update;
}

}  // namespace walker::hal
