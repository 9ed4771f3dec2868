#include "walker/hal/udp_speed_source.hpp"

#include <algorithm>
#include <numeric>
#include <utility>

namespace walker::hal {

std::uint64_t UdpSpeedStats::rejectedTotal() const noexcept {
  return std::accumulate(rejected.begin(), rejected.end(), std::uint64_t{0}) + not_allowed +
         oversize + replayed + out_of_order;
}

UdpSpeedSource::UdpSpeedSource(DatagramChannel& channel, Clock& clock, UdpSpeedOptions options)
    : channel_(channel),
      clock_(clock),
      options_(std::move(options)),
      windows_{protocol::ReplayWindow(options_.restart_after_ns),
               protocol::ReplayWindow(options_.restart_after_ns)} {}

bool UdpSpeedSource::allowed(std::uint32_t address) const noexcept {
  return options_.allow.empty() ||
         std::find(options_.allow.begin(), options_.allow.end(), address) != options_.allow.end();
}

SpeedUpdate UdpSpeedSource::read(msg::PatientSpeedSample& speed,
                                 msg::RobotPoseSample& pose) noexcept {
  SpeedUpdate update;
  for (int i = 0; i < kMaxPerCall; ++i) {
    ReceivedDatagram meta;
    const IoResult r = channel_.receive(buffer_, meta);
    if (r.status == IoStatus::kWouldBlock) break;
    if (!r.ok()) {
      ++stats_.channel_errors;
      break;
    }
    ++stats_.received;
    const std::int64_t now = clock_.nowNs();
    if (!allowed(meta.from.address)) {
      ++stats_.not_allowed;
      continue;
    }
    if (meta.truncated || r.bytes > protocol::kDatagramMaxSize) {
      ++stats_.oversize;
      continue;
    }
    protocol::SpeedDatagram d;
    const auto err = protocol::decodeDatagram(std::span<const std::uint8_t>(buffer_).first(r.bytes),
                                              options_.auth, d);
    if (err != protocol::DatagramError::kOk) {
      ++stats_.rejected[static_cast<std::size_t>(err)];
      continue;
    }
    auto& window = windows_[static_cast<std::size_t>(d.type) - 1];
    switch (window.check(d.sequence, now)) {
      case protocol::ReplayWindow::Verdict::kNewer:
        break;
      case protocol::ReplayWindow::Verdict::kReplayed:
        ++stats_.replayed;
        continue;
      case protocol::ReplayWindow::Verdict::kLate:
      case protocol::ReplayWindow::Verdict::kTooOld:
        ++stats_.out_of_order;
        continue;
    }
    ++stats_.accepted;
    if (d.type == protocol::DatagramType::kPatientSpeed) {
      speed.t_ns = now;
      speed.velocity = d.velocity;
      update.patient_speed = true;
    } else {
      pose.t_ns = now;
      pose.pose = d.pose;
      pose.velocity = d.velocity;
      update.robot_pose = true;
    }
  }
  return update;
}

}  // namespace walker::hal
