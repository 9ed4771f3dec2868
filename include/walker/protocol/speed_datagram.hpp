#pragma once
// The speed/pose datagram of SPEC §9 (byte table in docs/protocols.md): what the IR patient-
// speed sensor and the camera pose tracker send to walkerd over UDP.
//
//   0  magic "WLKR"      4  version (1)     5  type          6  flags (bit 0: HMAC trailer)
//   7  payload length    8  sequence u32   12  sender time i64 ns
//  20  payload (float64 LE values)   then CRC-32 u32 over bytes [0, 20 + n)
//   then, when flags bit 0 is set, HMAC-SHA256 over everything before it (32 bytes).
//
// Decoding is total: every byte sequence either yields a datagram or exactly one reason, which
// the receiver counts. Sequence numbers are checked separately by ReplayWindow, per type.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "walker/model/types.hpp"
#include "walker/protocol/authenticator.hpp"

namespace walker::protocol {

inline constexpr std::array<std::uint8_t, 4> kDatagramMagic = {'W', 'L', 'K', 'R'};
inline constexpr std::uint8_t kDatagramVersion = 1;
inline constexpr std::uint8_t kDatagramFlagHmac = 0x01;
inline constexpr std::size_t kDatagramHeaderSize = 20;
inline constexpr std::size_t kDatagramCrcSize = 4;
inline constexpr std::size_t kPatientSpeedPayloadSize = std::size_t{3} * 8;
inline constexpr std::size_t kRobotPosePayloadSize = std::size_t{6} * 8;
inline constexpr std::size_t kDatagramMaxSize =
    kDatagramHeaderSize + kRobotPosePayloadSize + kDatagramCrcSize + MessageAuthenticator::kTagSize;

enum class DatagramType : std::uint8_t {
  kPatientSpeed = 1,  // IR sensor: patient vx, vy (m/s), ω (rad/s), world frame
  kRobotPose = 2,     // camera: robot x, y (m), θ (rad), then vx, vy (m/s), ω (rad/s)
};
inline constexpr std::size_t kDatagramTypeCount = 2;

struct SpeedDatagram {
  DatagramType type = DatagramType::kPatientSpeed;
  std::uint32_t sequence = 0;
  std::int64_t sender_time_ns = 0;  // the sender's clock; walkerd ages data by receipt time
  Vec3 pose = Vec3::Zero();         // robot pose (kRobotPose only)
  Vec3 velocity = Vec3::Zero();     // patient velocity or robot velocity
};

/// Why a datagram was refused. The order is the order of the checks.
enum class DatagramError : std::uint8_t {
  kOk = 0,
  kTruncated,    // shorter than its header, or than the length it declares
  kBadMagic,     // not "WLKR"
  kBadVersion,   // a version this receiver does not speak
  kUnknownType,  // a message type this receiver does not know
  kBadLength,    // payload length wrong for the type, or bytes after the end
  kBadCrc,       // CRC-32 mismatch
  kMissingHmac,  // this receiver requires HMAC and the datagram has none
  kBadHmac,      // HMAC mismatch
  kNonFinite,    // a NaN or infinity in the payload
};
inline constexpr std::size_t kDatagramErrorCount = 10;
const char* toString(DatagramError e) noexcept;

/// Payload size of a type (0 for an unknown type).
std::size_t payloadSize(DatagramType type) noexcept;

/// Encodes `d` into `out`; with `auth` the HMAC trailer is added. Returns the size written,
/// 0 when `out` is too small.
std::size_t encodeDatagram(const SpeedDatagram& d, const MessageAuthenticator* auth,
                           std::span<std::uint8_t> out) noexcept;

/// Decodes one datagram. With `auth`, datagrams without a valid HMAC are refused; without it,
/// an HMAC trailer is accepted unverified (the CRC is still checked).
DatagramError decodeDatagram(std::span<const std::uint8_t> bytes, const MessageAuthenticator* auth,
                             SpeedDatagram& out) noexcept;

/// Sliding anti-replay window over 32-bit sequence numbers (after RFC 4303 §3.4.3), one per
/// stream. Only a sequence newer than every accepted one is used — the receiver wants the
/// latest value, not history — but the 64-entry bitmap tells a replayed datagram (seen before)
/// from a late one (reordered in the network). Sequence numbers wrap (serial arithmetic).
/// A stream silent for longer than `restart_after_ns` is re-armed by its next datagram, so a
/// restarted sender (sequence back to 0) is accepted again after that silence.
class ReplayWindow {
 public:
  enum class Verdict : std::uint8_t {
    kNewer,     // accept: newer than everything so far
    kReplayed,  // this sequence number was already accepted
    kLate,      // older than the newest, not seen before (reordered)
    kTooOld,    // older than the window can tell
  };
  static constexpr std::uint32_t kWindow = 64;

  explicit ReplayWindow(std::int64_t restart_after_ns = 2'000'000'000) noexcept
      : restart_after_ns_(restart_after_ns) {}

  /// Checks `sequence` received at `now_ns` and, when it is kNewer, records it.
  Verdict check(std::uint32_t sequence, std::int64_t now_ns) noexcept;
  void reset() noexcept { armed_ = false; }

 private:
  std::int64_t restart_after_ns_;
  bool armed_ = false;
  std::uint32_t newest_ = 0;
  std::uint64_t seen_ = 0;  // bit i: newest_ − i was accepted
  std::int64_t last_accept_ns_ = 0;
};

}  // namespace walker::protocol
