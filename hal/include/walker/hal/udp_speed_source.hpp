#pragma once
// The speed/pose datagrams of SPEC §9 drained from a datagram channel inside the cycle — the
// in-process simulated walker's path, deterministic on its virtual clock (walkerd on devices
// receives on its own thread instead: hal/udp_receiver.hpp). Every check is
// SpeedDatagramFilter's. At most kMaxPerCall datagrams per read(), so a flood costs bounded
// time per cycle (the rest wait in the channel).
#include <array>
#include <cstdint>

#include "walker/hal/clock.hpp"
#include "walker/hal/datagram_channel.hpp"
#include "walker/hal/speed_source.hpp"
#include "walker/protocol/speed_datagram.hpp"

namespace walker::hal {

class UdpSpeedSource final : public SpeedSource {
 public:
  static constexpr int kMaxPerCall = 64;

  UdpSpeedSource(DatagramChannel& channel, Clock& clock, UdpSpeedOptions options);
  UdpSpeedSource(const UdpSpeedSource&) = delete;
  UdpSpeedSource& operator=(const UdpSpeedSource&) = delete;

  SpeedUpdate read(msg::PatientSpeedSample& speed, msg::RobotPoseSample& pose) noexcept override;
  const UdpSpeedStats& stats() const noexcept override { return filter_.stats(); }
  bool authenticated() const noexcept override { return filter_.authenticated(); }

 private:
  DatagramChannel& channel_;
  Clock& clock_;
  SpeedDatagramFilter filter_;
  // One byte more than the largest valid datagram: anything that fills it is oversize.
  std::array<std::uint8_t, protocol::kDatagramMaxSize + 1> buffer_{};
};

/// Writes an accepted datagram into the loop's sample of its kind, stamped `now_ns` (walkerd
/// ages data by receipt time, never by the sender's clock).
void storeSample(const protocol::SpeedDatagram& d, std::int64_t now_ns,
                 msg::PatientSpeedSample& speed, msg::RobotPoseSample& pose,
                 SpeedUpdate& update) noexcept;

}  // namespace walker::hal
