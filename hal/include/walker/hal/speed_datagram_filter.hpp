#pragma once
// Every check a speed/pose datagram (SPEC §9, docs/protocols.md) passes before the loop may use
// it, in the order of their cost: the sender's address and the socket's role, the size, the
// message type against the role, then the codec (CRC-32, HMAC-SHA256, finite values), then the
// anti-replay window of its stream. Each refusal is counted per reason and per sender role.
//
// What is genuine and what is not (issue 22): a datagram that authenticates, or — without
// authentication — one that comes from a configured sensor's address, is the sensor's own; its
// failures (a NaN, a CRC the sensor itself got wrong) are the sensor's health. Everything else
// (an address no role names, a missing or wrong HMAC, a CRC error on a datagram whose HMAC does
// not verify, a replay, a message of the other role's type) is an *attack* counter: the
// supervisor's checksum storm counts sensor_checksum_errors only, so a sender who cannot forge a
// datagram cannot stop the walker by sending bad ones.
//
// Pure logic, no I/O: the receiving thread (UdpReceiver) or the in-process source
// (UdpSpeedSource) hands it each datagram. Allocation-free.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "walker/hal/datagram_channel.hpp"
#include "walker/protocol/speed_datagram.hpp"

namespace walker::hal {

/// Who sends a datagram: the camera (robot pose), the IR sensor (patient speed), or nobody the
/// configuration names.
enum class UdpRole : std::uint8_t { kCamera = 0, kIr = 1, kUnknown = 2 };
inline constexpr std::size_t kUdpRoleCount = 3;
const char* toString(UdpRole r) noexcept;  // "camera", "ir", "unknown"

/// What a socket stands for: the roles whose messages it may carry. A role socket is connected
/// to its sensor's address (the kernel delivers nothing else to it); the catch-all socket
/// carries every role when no role's address is configured, none when one is (what reaches it
/// then is from an unknown sender, counted and not decoded).
struct SocketRoles {
  bool camera = false;
  bool ir = false;
  static constexpr SocketRoles any() noexcept { return {true, true}; }
  static constexpr SocketRoles none() noexcept { return {false, false}; }
};

struct UdpRoleStats {
  std::uint64_t received = 0;  // datagrams taken from the socket
  std::uint64_t accepted = 0;  // passed every check and were newer than what we had
  std::array<std::uint64_t, protocol::kDatagramErrorCount> rejected{};  // by DatagramError
  std::uint64_t not_allowed = 0;     // sender not on hal.udp.allow
  std::uint64_t unknown_sender = 0;  // from an address no role names (roles configured)
  std::uint64_t wrong_role = 0;      // the other role's message type from this role's sender
  std::uint64_t oversize = 0;        // larger than any valid datagram
  std::uint64_t replayed = 0;        // a sequence number already accepted
  std::uint64_t out_of_order = 0;    // older than the newest accepted (late or too old)
  std::uint64_t kernel_dropped = 0;  // never read: the socket's receive buffer was full
  std::uint64_t attacks = 0;         // of the refusals above, those that are not the sensor's
  std::uint64_t rejectedTotal() const noexcept;  // every refusal (kernel drops not included)
  UdpRoleStats& operator+=(const UdpRoleStats& o) noexcept;
};

struct UdpSpeedStats {
  std::array<UdpRoleStats, kUdpRoleCount> by_role;  // by UdpRole
  std::uint64_t channel_errors = 0;                 // the socket itself failed
  /// CRC errors of genuine datagrams: the only UDP errors the checksum storm counts.
  std::uint64_t sensor_checksum_errors = 0;
  UdpRoleStats total() const noexcept;
  const UdpRoleStats& role(UdpRole r) const noexcept {
    return by_role[static_cast<std::size_t>(r)];
  }
};

struct UdpSpeedOptions {
  std::vector<std::uint32_t> allow;                      // IPv4 senders accepted; empty = any
  const protocol::MessageAuthenticator* auth = nullptr;  // required HMAC; nullptr = none
  std::int64_t restart_after_ns = 2'000'000'000;         // ReplayWindow re-arm after silence
};

class SpeedDatagramFilter {
 public:
  explicit SpeedDatagramFilter(UdpSpeedOptions options);

  /// Checks one datagram that arrived at `now_ns` on a socket standing for `roles`: true with
  /// `out` set when the loop may use it. `size` is the datagram's real size (more than
  /// bytes.size() when it was truncated).
  bool accept(std::span<const std::uint8_t> bytes, std::size_t size, const Endpoint& from,
              SocketRoles roles, std::int64_t now_ns, protocol::SpeedDatagram& out) noexcept;

  /// `more` datagrams the kernel dropped on a socket of `role` (its receive buffer was full).
  void kernelDropped(UdpRole role, std::uint64_t more) noexcept;
  void channelError() noexcept { ++stats_.channel_errors; }

  const UdpSpeedStats& stats() const noexcept { return stats_; }
  bool authenticated() const noexcept { return options_.auth != nullptr; }

 private:
  bool allowed(std::uint32_t address) const noexcept;
  bool signedBySensor(std::span<const std::uint8_t> bytes) const noexcept;

  UdpSpeedOptions options_;
  std::array<protocol::ReplayWindow, protocol::kDatagramTypeCount> windows_;
  UdpSpeedStats stats_;
};

}  // namespace walker::hal
