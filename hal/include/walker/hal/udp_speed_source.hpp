#pragma once
// The speed/pose datagrams of SPEC §9 from a datagram channel (UDP in production): optional
// source allowlist, optional HMAC-SHA256, one anti-replay window per message type, and a
// counter for every reason a datagram was refused. At most kMaxPerCall datagrams per read(),
// so a flood costs bounded time per cycle (the rest wait in the socket buffer).
#include <array>
#include <cstdint>
#include <vector>

#include "walker/hal/clock.hpp"
#include "walker/hal/datagram_channel.hpp"
#include "walker/hal/speed_source.hpp"
#include "walker/protocol/speed_datagram.hpp"

namespace walker::hal {

struct UdpSpeedStats {
  std::uint64_t received = 0;  // datagrams taken from the channel
  std::uint64_t accepted = 0;  // passed every check and were newer than what we had
  std::array<std::uint64_t, protocol::kDatagramErrorCount> rejected{};  // by DatagramError
  std::uint64_t not_allowed = 0;   // sender not on the allowlist
  std::uint64_t oversize = 0;      // larger than any valid datagram
  std::uint64_t replayed = 0;      // a sequence number already accepted
  std::uint64_t out_of_order = 0;  // older than the newest accepted (late or too old)
  std::uint64_t channel_errors = 0;
  std::uint64_t rejectedTotal() const noexcept;
};

struct UdpSpeedOptions {
  std::vector<std::uint32_t> allow;                      // IPv4 senders accepted; empty = any
  const protocol::MessageAuthenticator* auth = nullptr;  // required HMAC; nullptr = none
  std::int64_t restart_after_ns = 2'000'000'000;         // ReplayWindow re-arm after silence
};

class UdpSpeedSource final : public SpeedSource {
 public:
  static constexpr int kMaxPerCall = 64;

  UdpSpeedSource(DatagramChannel& channel, Clock& clock, UdpSpeedOptions options);
  UdpSpeedSource(const UdpSpeedSource&) = delete;
  UdpSpeedSource& operator=(const UdpSpeedSource&) = delete;

  SpeedUpdate read(msg::PatientSpeedSample& speed, msg::RobotPoseSample& pose) noexcept override;
  const UdpSpeedStats& stats() const noexcept { return stats_; }
  /// False only when built without an authenticator (hal.udp.authentication = "none").
  bool authenticated() const noexcept { return options_.auth != nullptr; }

 private:
  bool allowed(std::uint32_t address) const noexcept;

  DatagramChannel& channel_;
  Clock& clock_;
  UdpSpeedOptions options_;
  std::array<protocol::ReplayWindow, protocol::kDatagramTypeCount> windows_;
  // One byte more than the largest valid datagram: anything that fills it is oversize.
  std::array<std::uint8_t, protocol::kDatagramMaxSize + 1> buffer_{};
  UdpSpeedStats stats_;
};

}  // namespace walker::hal
