#include "walker/hal/sim_fault_injector.hpp"

#include <algorithm>
#include <limits>

#include "walker/protocol/speed_datagram.hpp"
#include "walker/protocol/wheel_frames.hpp"
#include "walker/protocol/witmotion.hpp"
#include "walker/sim/device_simulator.hpp"

namespace walker::hal {

namespace {

constexpr std::int64_t ns(double s) noexcept {
  return static_cast<std::int64_t>(s * 1e9);
}

/// Every third packet, so that a good packet lies between two bad ones and the decoder counts
/// each bad checksum once (it counts a failed boundary only while in sync).
constexpr std::uint64_t kCorruptEvery = 3;

}  // namespace

const char* toString(InjectedFault f) noexcept {
  switch (f) {
    case InjectedFault::kImuStall:
      return "imu_stall";
    case InjectedFault::kImuDropout:
      return "imu_dropout";
    case InjectedFault::kImuChecksumBurst:
      return "imu_checksum_burst";
    case InjectedFault::kImuChecksumStorm:
      return "imu_checksum_storm";
    case InjectedFault::kUdpBadCrc:
      return "udp_bad_crc";
    case InjectedFault::kUdpNonFinite:
      return "udp_non_finite";
    case InjectedFault::kSpeedStall:
      return "speed_stall";
    case InjectedFault::kPoseStall:
      return "pose_stall";
    case InjectedFault::kDriveSilent:
      return "drive_silent";
    case InjectedFault::kDriveFaultFrame:
      return "drive_fault_frame";
    case InjectedFault::kCanErrorBurst:
      return "can_error_burst";
    case InjectedFault::kCanErrorStorm:
      return "can_error_storm";
    case InjectedFault::kPoseJump:
      return "pose_jump";
  }
  return "unknown";
}

bool SimFaultInjector::busy(std::int64_t now_ns) const noexcept {
  return any_ && (now_ns < end_ns_ || to_corrupt_ > 0 || can_inject_pos_ < can_inject_size_);
}

bool SimFaultInjector::start(InjectedFault f, std::int64_t now_ns) noexcept {
  if (busy(now_ns)) return false;
  any_ = true;
  kind_ = f;
  start_ns_ = now_ns;
  end_ns_ = now_ns;
  to_corrupt_ = 0;
  can_inject_size_ = can_inject_pos_ = 0;
  switch (f) {
    case InjectedFault::kImuStall:
    case InjectedFault::kImuDropout:
    case InjectedFault::kPoseStall:
    case InjectedFault::kDriveSilent:
    case InjectedFault::kPoseJump:
      end_ns_ = now_ns + ns(kStallS);
      break;
    case InjectedFault::kSpeedStall:
      end_ns_ = now_ns + ns(kSpeedStallS);
      break;
    case InjectedFault::kImuChecksumBurst:
    case InjectedFault::kUdpBadCrc:
      to_corrupt_ = kSmallBurst;
      break;
    case InjectedFault::kImuChecksumStorm:
      to_corrupt_ = kStormBurst;
      break;
    case InjectedFault::kUdpNonFinite:
      to_corrupt_ = 1;
      break;
    case InjectedFault::kDriveFaultFrame: {
      protocol::CanFrame frame;
      protocol::encode(protocol::DriveFaultFrame{1, protocol::kFaultOvertemperature}, frame);
      std::array<char, protocol::kSlcanMaxLine> line{};
      can_inject_size_ = protocol::encodeSlcanFrame(frame, line);
      std::copy(line.begin(), line.begin() + static_cast<std::ptrdiff_t>(can_inject_size_),
                can_inject_.begin());
      break;
    }
    case InjectedFault::kCanErrorBurst:
    case InjectedFault::kCanErrorStorm:
      can_inject_size_ =
          static_cast<std::size_t>(f == InjectedFault::kCanErrorBurst ? kSmallBurst : kStormBurst);
      std::fill_n(can_inject_.begin(), can_inject_size_, protocol::kSlcanBell);
      break;
  }
  ++started_[static_cast<std::size_t>(f)];
  return true;
}

std::size_t SimFaultInjector::readImu(sim::DeviceSimulator& d,
                                      std::span<std::uint8_t> into) noexcept {
  const std::int64_t now = d.nowNs();
  if (windowOpen(InjectedFault::kImuStall, now)) return 0;  // the bytes wait in the link
  const std::size_t n = d.readImu(into);
  const bool corrupting = to_corrupt_ > 0 && (kind_ == InjectedFault::kImuChecksumBurst ||
                                              kind_ == InjectedFault::kImuChecksumStorm);
  std::size_t out = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::uint8_t b = into[i];
    const std::uint64_t pos = imu_offset_ % protocol::kWitPacketSize;
    const std::uint64_t packet = imu_offset_ / protocol::kWitPacketSize;
    ++imu_offset_;
    if (pos == 0) imu_dropping_ = windowOpen(InjectedFault::kImuDropout, now);
    if (imu_dropping_) continue;
    if (corrupting && to_corrupt_ > 0 && pos == protocol::kWitPacketSize - 1 &&
        packet % kCorruptEvery == 0) {
      b = static_cast<std::uint8_t>(b ^ 0xFFU);  // the checksum byte, certainly wrong now
      --to_corrupt_;
    }
    into[out++] = b;
  }
  return out;
}

std::size_t SimFaultInjector::readCan(sim::DeviceSimulator& d,
                                      std::span<std::uint8_t> into) noexcept {
  const std::int64_t now = d.nowNs();
  std::size_t out = 0;
  while (out < into.size()) {
    // Injected lines go in whole, between two of the adapter's lines.
    if (can_inject_pos_ < can_inject_size_ && (can_line_start_ || can_inject_pos_ > 0)) {
      into[out++] = static_cast<std::uint8_t>(can_inject_[can_inject_pos_++]);
      continue;
    }
    std::uint8_t b = 0;
    if (d.readCan(std::span<std::uint8_t>(&b, 1)) == 0) break;
    if (can_line_start_) can_dropping_ = windowOpen(InjectedFault::kDriveSilent, now);
    can_line_start_ = b == static_cast<std::uint8_t>(protocol::kSlcanOk) ||
                      b == static_cast<std::uint8_t>(protocol::kSlcanBell);
    if (!can_dropping_) into[out++] = b;
  }
  return out;
}

bool SimFaultInjector::corruptDatagram(std::span<std::uint8_t> bytes) noexcept {
  if (kind_ == InjectedFault::kUdpBadCrc) {
    bytes[protocol::kDatagramHeaderSize] ^= 0x01U;  // a payload bit: the CRC no longer matches
    return true;
  }
  protocol::SpeedDatagram g;
  if (protocol::decodeDatagram(bytes, nullptr, g) != protocol::DatagramError::kOk ||
      g.type != protocol::DatagramType::kPatientSpeed)
    return false;  // the next patient-speed datagram carries it
  g.velocity.x() = std::numeric_limits<double>::quiet_NaN();
  return protocol::encodeDatagram(g, auth_, bytes) == bytes.size();
}

std::size_t SimFaultInjector::takeDatagram(sim::DeviceSimulator& d,
                                           std::span<std::uint8_t> into) noexcept {
  const std::int64_t now = d.nowNs();
  const bool speed_stall = windowOpen(InjectedFault::kSpeedStall, now);
  const bool pose_stall = windowOpen(InjectedFault::kPoseStall, now);
  const bool pose_jump = windowOpen(InjectedFault::kPoseJump, now);
  const bool corrupting = to_corrupt_ > 0 && (kind_ == InjectedFault::kUdpBadCrc ||
                                              kind_ == InjectedFault::kUdpNonFinite);
  for (;;) {
    const std::size_t n = d.takeDatagram(into);
    if (n == 0) return 0;
    const std::span<std::uint8_t> bytes = into.first(n);
    if (speed_stall || pose_stall) {
      protocol::SpeedDatagram g;
      const bool ok = protocol::decodeDatagram(bytes, nullptr, g) == protocol::DatagramError::kOk;
      const auto stalled =
          speed_stall ? protocol::DatagramType::kPatientSpeed : protocol::DatagramType::kRobotPose;
      if (ok && g.type == stalled) continue;  // lost on the way
    }
    if (corrupting && to_corrupt_ > 0 && corruptDatagram(bytes)) --to_corrupt_;
    if (pose_jump) {  // the camera's own datagram, correctly signed, with the jumped pose
      protocol::SpeedDatagram g;
      if (protocol::decodeDatagram(bytes, nullptr, g) == protocol::DatagramError::kOk &&
          g.type == protocol::DatagramType::kRobotPose) {
        g.pose.x() += kPoseJumpM;
        if (protocol::encodeDatagram(g, auth_, bytes) != bytes.size()) return 0;
      }
    }
    return n;
  }
}

}  // namespace walker::hal
