#include "walker/protocol/speed_datagram.hpp"

#include <algorithm>
#include <cmath>

#include "walker/protocol/bytes.hpp"
#include "walker/protocol/crc32.hpp"

namespace walker::protocol {

const char* toString(DatagramError e) noexcept {
  switch (e) {
    case DatagramError::kOk:
      return "ok";
    case DatagramError::kTruncated:
      return "truncated";
    case DatagramError::kBadMagic:
      return "bad_magic";
    case DatagramError::kBadVersion:
      return "bad_version";
    case DatagramError::kUnknownType:
      return "unknown_type";
    case DatagramError::kBadLength:
      return "bad_length";
    case DatagramError::kBadCrc:
      return "bad_crc";
    case DatagramError::kMissingHmac:
      return "missing_hmac";
    case DatagramError::kBadHmac:
      return "bad_hmac";
    case DatagramError::kNonFinite:
      return "non_finite";
  }
  return "unknown";
}

std::size_t payloadSize(DatagramType type) noexcept {
  switch (type) {
    case DatagramType::kPatientSpeed:
      return kPatientSpeedPayloadSize;
    case DatagramType::kRobotPose:
      return kRobotPosePayloadSize;
  }
  return 0;
}

std::size_t encodeDatagram(const SpeedDatagram& d, const MessageAuthenticator* auth,
                           std::span<std::uint8_t> out) noexcept {
  const std::size_t n = payloadSize(d.type);
  const std::size_t body = kDatagramHeaderSize + n;
  const std::size_t total =
      body + kDatagramCrcSize + (auth != nullptr ? MessageAuthenticator::kTagSize : 0);
  if (n == 0 || out.size() < total) return 0;
  std::copy(kDatagramMagic.begin(), kDatagramMagic.end(), out.begin());
  out[4] = kDatagramVersion;
  out[5] = static_cast<std::uint8_t>(d.type);
  out[6] = auth != nullptr ? kDatagramFlagHmac : 0;
  out[7] = static_cast<std::uint8_t>(n);
  putU32(out, 8, d.sequence);
  putU64(out, 12, static_cast<std::uint64_t>(d.sender_time_ns));
  std::size_t at = kDatagramHeaderSize;
  auto put3 = [&](const Vec3& v) {
    for (int k = 0; k < 3; ++k, at += 8)
      putF64(out, at, v[k]);
  };
  if (d.type == DatagramType::kRobotPose) put3(d.pose);
  put3(d.velocity);
  putU32(out, body, crc32(out.first(body)));
  if (auth != nullptr)
    auth->sign(out.first(body + kDatagramCrcSize),
               out.subspan(body + kDatagramCrcSize).first<MessageAuthenticator::kTagSize>());
  return total;
}

DatagramError decodeDatagram(std::span<const std::uint8_t> b, const MessageAuthenticator* auth,
                             SpeedDatagram& out) noexcept {
  if (b.size() < kDatagramHeaderSize) return DatagramError::kTruncated;
  if (!std::equal(kDatagramMagic.begin(), kDatagramMagic.end(), b.begin()))
    return DatagramError::kBadMagic;
  if (b[4] != kDatagramVersion) return DatagramError::kBadVersion;
  const auto type = static_cast<DatagramType>(b[5]);
  const std::size_t expected = payloadSize(type);
  if (expected == 0) return DatagramError::kUnknownType;
  const std::size_t n = b[7];
  const bool has_mac = (b[6] & kDatagramFlagHmac) != 0;
  const std::size_t body = kDatagramHeaderSize + n;
  const std::size_t total =
      body + kDatagramCrcSize + (has_mac ? MessageAuthenticator::kTagSize : 0);
  if (b.size() < total) return DatagramError::kTruncated;
  if (n != expected || b.size() != total || (b[6] & ~kDatagramFlagHmac) != 0)
    return DatagramError::kBadLength;
  if (getU32(b, body) != crc32(b.first(body))) return DatagramError::kBadCrc;
  if (auth != nullptr) {
    if (!has_mac) return DatagramError::kMissingHmac;
    if (!auth->verify(b.first(body + kDatagramCrcSize),
                      b.subspan(body + kDatagramCrcSize).first<MessageAuthenticator::kTagSize>()))
      return DatagramError::kBadHmac;
  }
  SpeedDatagram d;
  d.type = type;
  d.sequence = getU32(b, 8);
  d.sender_time_ns = static_cast<std::int64_t>(getU64(b, 12));
  std::size_t at = kDatagramHeaderSize;
  auto get3 = [&](Vec3& v) {
    for (int k = 0; k < 3; ++k, at += 8)
      v[k] = getF64(b, at);
  };
  if (type == DatagramType::kRobotPose) get3(d.pose);
  get3(d.velocity);
  if (!d.pose.allFinite() || !d.velocity.allFinite()) return DatagramError::kNonFinite;
  out = d;
  return DatagramError::kOk;
}

ReplayWindow::Verdict ReplayWindow::check(std::uint32_t sequence, std::int64_t now_ns) noexcept {
  if (armed_ && now_ns - last_accept_ns_ > restart_after_ns_) armed_ = false;
  if (!armed_) {
    armed_ = true;
    newest_ = sequence;
    seen_ = 1;
    last_accept_ns_ = now_ns;
    return Verdict::kNewer;
  }
  // Serial-number arithmetic: the signed 32-bit difference orders sequences across the wrap.
  const auto ahead = static_cast<std::int32_t>(sequence - newest_);
  if (ahead > 0) {
    const auto shift = static_cast<std::uint32_t>(ahead);
    seen_ = shift >= kWindow ? 0 : seen_ << shift;
    seen_ |= 1;
    newest_ = sequence;
    last_accept_ns_ = now_ns;
    return Verdict::kNewer;
  }
  const auto behind = static_cast<std::uint32_t>(-static_cast<std::int64_t>(ahead));
  if (behind >= kWindow) return Verdict::kTooOld;
  return (seen_ >> behind) & 1U ? Verdict::kReplayed : Verdict::kLate;
}

}  // namespace walker::protocol
