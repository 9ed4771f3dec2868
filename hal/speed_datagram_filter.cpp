#include "walker/hal/speed_datagram_filter.hpp"

#include <algorithm>
#include <numeric>
#include <utility>

namespace walker::hal {

namespace {

constexpr std::size_t kTypeByte = 5;
constexpr std::size_t kFlagsByte = 6;
constexpr std::size_t kLengthByte = 7;

/// The role a datagram is counted under: the socket's, when it stands for one; else the role
/// its type byte claims (one socket for both, the in-process source), unknown when it has none.
UdpRole roleOf(std::span<const std::uint8_t> b, SocketRoles roles) noexcept {
  if (roles.camera != roles.ir) return roles.camera ? UdpRole::kCamera : UdpRole::kIr;
  if (!roles.camera || b.size() <= kTypeByte) return UdpRole::kUnknown;
  switch (static_cast<protocol::DatagramType>(b[kTypeByte])) {
    case protocol::DatagramType::kRobotPose:
      return UdpRole::kCamera;
    case protocol::DatagramType::kPatientSpeed:
      return UdpRole::kIr;
  }
  return UdpRole::kUnknown;
}

bool carries(SocketRoles roles, protocol::DatagramType type) noexcept {
  return type == protocol::DatagramType::kRobotPose ? roles.camera : roles.ir;
}

}  // namespace

const char* toString(UdpRole r) noexcept {
  switch (r) {
    case UdpRole::kCamera:
      return "camera";
    case UdpRole::kIr:
      return "ir";
    case UdpRole::kUnknown:
      break;
  }
  return "unknown";
}

std::uint64_t UdpRoleStats::rejectedTotal() const noexcept {
  return std::accumulate(rejected.begin(), rejected.end(), std::uint64_t{0}) + not_allowed +
         unknown_sender + wrong_role + oversize + replayed + out_of_order;
}

UdpRoleStats& UdpRoleStats::operator+=(const UdpRoleStats& o) noexcept {
  received += o.received;
  accepted += o.accepted;
  for (std::size_t i = 0; i < rejected.size(); ++i)
    rejected[i] += o.rejected[i];
  not_allowed += o.not_allowed;
  unknown_sender += o.unknown_sender;
  wrong_role += o.wrong_role;
  oversize += o.oversize;
  replayed += o.replayed;
  out_of_order += o.out_of_order;
  kernel_dropped += o.kernel_dropped;
  attacks += o.attacks;
  return *this;
}

UdpRoleStats UdpSpeedStats::total() const noexcept {
  UdpRoleStats t;
  for (const auto& r : by_role)
    t += r;
  return t;
}

SpeedDatagramFilter::SpeedDatagramFilter(UdpSpeedOptions options)
    : options_(std::move(options)),
      windows_{protocol::ReplayWindow(options_.restart_after_ns),
               protocol::ReplayWindow(options_.restart_after_ns)} {}

bool SpeedDatagramFilter::allowed(std::uint32_t address) const noexcept {
  return options_.allow.empty() ||
         std::find(options_.allow.begin(), options_.allow.end(), address) != options_.allow.end();
}

bool SpeedDatagramFilter::signedBySensor(std::span<const std::uint8_t> b) const noexcept {
  // The HMAC covers the CRC: a CRC error under a tag that verifies is the sensor's own encoder
  // at fault. The codec has checked the length and the flags before the CRC.
  constexpr std::size_t kTag = protocol::MessageAuthenticator::kTagSize;
  if ((b[kFlagsByte] & protocol::kDatagramFlagHmac) == 0) return false;
  const std::size_t signed_bytes =
      protocol::kDatagramHeaderSize + b[kLengthByte] + protocol::kDatagramCrcSize;
  return options_.auth->verify(b.first(signed_bytes), b.subspan(signed_bytes).first<kTag>());
}

void SpeedDatagramFilter::kernelDropped(UdpRole role, std::uint64_t more) noexcept {
  stats_.by_role[static_cast<std::size_t>(role)].kernel_dropped += more;
}

bool SpeedDatagramFilter::accept(std::span<const std::uint8_t> b, std::size_t size,
                                 const Endpoint& from, SocketRoles roles, std::int64_t now_ns,
                                 protocol::SpeedDatagram& out) noexcept {
  const UdpRole role = roleOf(b, roles);
  UdpRoleStats& st = stats_.by_role[static_cast<std::size_t>(role)];
  ++st.received;
  // Cheapest first: nothing below costs more than a compare until the codec.
  if (!roles.camera && !roles.ir) {
    ++st.unknown_sender;
    ++st.attacks;
    return false;
  }
  if (!allowed(from.address)) {
    ++st.not_allowed;
    ++st.attacks;
    return false;
  }
  if (size > protocol::kDatagramMaxSize || size > b.size()) {
    ++st.oversize;
    st.attacks += options_.auth != nullptr ? 1 : 0;
    return false;
  }
  const bool typed = b.size() > kTypeByte &&
                     protocol::payloadSize(static_cast<protocol::DatagramType>(b[kTypeByte])) != 0;
  if (typed && !carries(roles, static_cast<protocol::DatagramType>(b[kTypeByte]))) {
    ++st.wrong_role;
    ++st.attacks;
    return false;
  }
  protocol::SpeedDatagram d;
  const auto err = protocol::decodeDatagram(b, options_.auth, d);
  if (err != protocol::DatagramError::kOk) {
    ++st.rejected[static_cast<std::size_t>(err)];
    // Without authentication the sender's address is all there is (a role's socket hears only
    // its sensor, the catch-all only allowed senders): every error is the sensor's. With it, a
    // finite-value error passed the HMAC; a CRC error is the sensor's only under its own tag.
    const bool sensors_own = options_.auth == nullptr ||
                             err == protocol::DatagramError::kNonFinite ||
                             (err == protocol::DatagramError::kBadCrc && signedBySensor(b));
    if (err == protocol::DatagramError::kBadCrc && sensors_own) ++stats_.sensor_checksum_errors;
    st.attacks += sensors_own ? 0 : 1;
    return false;
  }
  auto& window = windows_[static_cast<std::size_t>(d.type) - 1];
  switch (window.check(d.sequence, now_ns)) {
    case protocol::ReplayWindow::Verdict::kNewer:
      break;
    case protocol::ReplayWindow::Verdict::kReplayed:
      ++st.replayed;
      ++st.attacks;
      return false;
    case protocol::ReplayWindow::Verdict::kLate:
    case protocol::ReplayWindow::Verdict::kTooOld:
      ++st.out_of_order;
      return false;
  }
  ++st.accepted;
  out = d;
  return true;
}

}  // namespace walker::hal
