#include "walker/sim/device_simulator.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "walker/protocol/witmotion.hpp"

namespace walker::sim {

namespace {

bool probability(double p) noexcept {
  return std::isfinite(p) && p >= 0.0 && p <= 1.0;
}

std::int64_t every(int base_rate_hz, double rate_hz, const char* name) {
  const double ratio = base_rate_hz / rate_hz;
  const long r = std::lround(ratio);
  if (!(rate_hz > 0.0) || r < 1 || std::abs(ratio - static_cast<double>(r)) > 1e-9)
    throw std::invalid_argument(std::string(name) + " must divide the simulator base rate");
  return r;
}

const DeviceSimParams& checked(const DeviceSimParams& d) {
  if (auto e = d.validate(); !e.empty()) throw std::invalid_argument(e);
  return d;
}

}  // namespace

std::string WireFaults::validate() const {
  std::ostringstream s;
  const std::pair<const char*, double> ps[] = {
      {"imu_garbage_probability", imu_garbage_probability},
      {"imu_drop_probability", imu_drop_probability},
      {"udp_loss_probability", udp_loss_probability},
      {"udp_duplicate_probability", udp_duplicate_probability},
      {"udp_reorder_probability", udp_reorder_probability},
      {"can_error_probability", can_error_probability},
      {"imu_checksum_probability", imu_checksum_probability}};
  for (const auto& [name, p] : ps)
    if (!probability(p)) {
      s << name << " must be a probability in [0, 1], got " << p;
      return s.str();
    }
  if (!(std::isfinite(imu_stall_period_s) && imu_stall_period_s >= 0.0))
    s << "imu_stall_period_s must be >= 0, got " << imu_stall_period_s;
  else if (!(std::isfinite(imu_stall_s) && imu_stall_s >= 0.0 &&
             (imu_stall_period_s == 0.0 || imu_stall_s < imu_stall_period_s)))
    s << "imu_stall_s must be >= 0 and shorter than imu_stall_period_s, got " << imu_stall_s;
  return s.str();
}

std::string DeviceSimParams::validate() const {
  std::ostringstream s;
  if (!(std::isfinite(drive_feedback_rate_hz) && drive_feedback_rate_hz > 0.0))
    s << "drive_feedback_rate_hz must be > 0, got " << drive_feedback_rate_hz;
  else if (!(std::isfinite(drive_status_rate_hz) && drive_status_rate_hz > 0.0))
    s << "drive_status_rate_hz must be > 0, got " << drive_status_rate_hz;
  else if (!(std::isfinite(drive_timeout_s) && drive_timeout_s > 0.0))
    s << "drive_timeout_s must be > 0, got " << drive_timeout_s;
  else if (can_bitrate <= 0 ||
           protocol::slcanBitrateCode(static_cast<std::uint32_t>(can_bitrate)) < 0)
    s << "can_bitrate has no SLCAN code, got " << can_bitrate;
  else if (auto f = faults.validate(); !f.empty())
    s << "faults." << f;
  return s.str();
}

DeviceSimulator::DeviceSimulator(const SimParams& sim, const DeviceSimParams& devices,
                                 const protocol::MessageAuthenticator* auth,
                                 const path::Path* patient_path)
    : params_(checked(devices)),
      auth_(auth),
      walker_(sim, patient_path),
      fault_rng_(devices.fault_seed),
      feedback_every_(
          every(sim.base_rate_hz, devices.drive_feedback_rate_hz, "drive_feedback_rate_hz")),
      status_every_(every(sim.base_rate_hz, devices.drive_status_rate_hz, "drive_status_rate_hz")) {
  if (params_.faults.imu_stall_period_s > 0.0)
    next_stall_ns_ = std::llround(params_.faults.imu_stall_period_s * 1e9);
  pumpSensors();  // the sensors' samples at t = 0 are on the wire from the start
}

bool DeviceSimulator::setFaults(const WireFaults& faults) noexcept {
  try {
    if (!faults.validate().empty()) return false;
  } catch (...) {  // validate() builds a message; out of memory is a refusal too
    return false;
  }
  params_.faults = faults;
  next_stall_ns_ = faults.imu_stall_period_s > 0.0
                       ? walker_.nowNs() + std::llround(faults.imu_stall_period_s * 1e9)
                       : -1;
  return true;
}

bool DeviceSimulator::advanceTo(std::int64_t t_ns) noexcept {
  while (walker_.nowNs() < t_ns) {
    if (!walker_.advanceTo(walker_.nowNs() + walker_.tickNs())) return false;
    ++tick_;
    pumpSensors();
    stepDrives();
  }
  return true;
}

void DeviceSimulator::pumpSensors() noexcept {
  msg::ImuSample imu;
  while (walker_.popImu(imu))
    emitImu(imu);
  msg::PatientSpeedSample speed;
  if (walker_.takePatientSpeed(speed)) {
    protocol::SpeedDatagram d;
    d.type = protocol::DatagramType::kPatientSpeed;
    d.sequence = speed_sequence_++;
    d.sender_time_ns = speed.t_ns;
    d.velocity = speed.velocity;
    emitDatagram(d);
  }
  msg::RobotPoseSample pose;
  if (walker_.takePose(pose)) {
    protocol::SpeedDatagram d;
    d.type = protocol::DatagramType::kRobotPose;
    d.sequence = pose_sequence_++;
    d.sender_time_ns = pose.t_ns;
    d.pose = pose.pose;
    d.velocity = pose.velocity;
    emitDatagram(d);
  }
}

void DeviceSimulator::emitImu(const msg::ImuSample& s) noexcept {
  const WireFaults& f = params_.faults;
  if (next_stall_ns_ >= 0 && s.t_ns >= next_stall_ns_) {
    stall_until_ns_ = s.t_ns + std::llround(f.imu_stall_s * 1e9);
    next_stall_ns_ += std::llround(f.imu_stall_period_s * 1e9);
    ++stats_.imu_stalls;
  }
  if (chance(f.imu_garbage_probability)) {
    const int n = 1 + static_cast<int>(fault_rng_.next() % 16);
    for (int i = 0; i < n; ++i)
      imu_out_.push(static_cast<std::uint8_t>(fault_rng_.next()));
    ++stats_.imu_garbage_bursts;
    stats_.imu_garbage_bytes += static_cast<std::uint64_t>(n);
  }
  if (chance(f.imu_drop_probability)) {
    ++stats_.imu_dropped;
    return;
  }
  std::array<std::uint8_t, protocol::kWitCycleMaxSize> bytes{};
  // The clock wraps at midnight, as the device's does, both ways: a jump (walkersim's fault
  // schedule) may set it back past midnight.
  constexpr std::int64_t kMsPerDay = 86'400'000;
  const std::int64_t clock_ms =
      std::llround(params_.imu_clock_start_s * 1000.0) + s.t_ns / 1'000'000 + f.imu_time_jump_ms;
  const std::int64_t device_ms =
      params_.imu_time_packets ? (clock_ms % kMsPerDay + kMsPerDay) % kMsPerDay : -1;
  const std::size_t n = protocol::encodeWitMotionCycle(s, device_ms, bytes);
  if (chance(f.imu_checksum_probability)) {
    // The last byte of the cycle is its last packet's checksum: one wrong byte, the packet
    // is refused whole and the decoder finds the next boundary without hunting.
    bytes[n - 1] = static_cast<std::uint8_t>(bytes[n - 1] + 1);
    ++stats_.imu_bad_checksums;
  }
  const std::uint64_t lost_before = imu_out_.overwritten();
  for (std::size_t i = 0; i < n; ++i)
    imu_out_.push(bytes[i]);
  stats_.imu_overflow_bytes += imu_out_.overwritten() - lost_before;
  ++stats_.imu_samples;
}

void DeviceSimulator::discardImu() noexcept {
  std::uint8_t b = 0;
  while (imu_out_.pop(b)) {
  }
}

std::size_t DeviceSimulator::readImu(std::span<std::uint8_t> out) noexcept {
  if (stall_until_ns_ >= 0 && walker_.nowNs() < stall_until_ns_) return 0;
  std::size_t n = 0;
  while (n < out.size() && imu_out_.pop(out[n]))
    ++n;
  return n;
}

void DeviceSimulator::emitDatagram(const protocol::SpeedDatagram& datagram) noexcept {
  const WireFaults& f = params_.faults;
  const auto type_bit = static_cast<std::uint8_t>(1U << (static_cast<unsigned>(datagram.type) - 1));
  if ((f.udp_mute & type_bit) != 0 || chance(f.udp_loss_probability)) {
    ++stats_.udp_lost;
    return;
  }
  protocol::SpeedDatagram d = datagram;
  d.sequence =
      static_cast<std::uint32_t>(d.sequence + static_cast<std::uint64_t>(f.udp_sequence_jump));
  if ((f.udp_nonfinite & type_bit) != 0) d.velocity.x() = std::numeric_limits<double>::quiet_NaN();
  if (d.type == protocol::DatagramType::kRobotPose) {
    d.pose.x() += f.udp_pose_offset_m;
    d.pose.z() += f.udp_pose_turn_rad;
  }
  Datagram g;
  g.size = protocol::encodeDatagram(d, auth_, g.bytes);
  const bool duplicate = chance(f.udp_duplicate_probability);
  if (!holding_ && chance(f.udp_reorder_probability)) {
    held_ = g;
    holding_ = true;
    ++stats_.udp_reordered;
    return;
  }
  queueDatagram(g);
  if (duplicate) {
    queueDatagram(g);
    ++stats_.udp_duplicated;
  }
  if (holding_) {
    queueDatagram(held_);
    holding_ = false;
  }
}

void DeviceSimulator::queueDatagram(const Datagram& d) noexcept {
  if (datagrams_.full()) ++stats_.udp_overflow;
  datagrams_.push(d);
  ++stats_.udp_datagrams;
}

std::size_t DeviceSimulator::takeDatagram(std::span<std::uint8_t> out) noexcept {
  if (datagrams_.empty() || out.size() < datagrams_[0].size) return 0;
  Datagram d;
  datagrams_.pop(d);
  std::copy(d.bytes.begin(), d.bytes.begin() + static_cast<std::ptrdiff_t>(d.size), out.begin());
  return d.size;
}

void DeviceSimulator::emitCanLine(std::span<const char> line) noexcept {
  const std::uint64_t lost_before = can_out_.overwritten();
  for (const char c : line)
    can_out_.push(static_cast<std::uint8_t>(c));
  stats_.can_overflow_bytes += can_out_.overwritten() - lost_before;
}

void DeviceSimulator::emitCanFrame(const protocol::CanFrame& f) noexcept {
  if (!can_open_) return;  // a closed channel does not forward bus traffic
  const WireFaults& faults = params_.faults;
  if (faults.can_silent || faults.can_bus_off || !bitrate_matches_) {
    ++stats_.can_silenced_frames;
    return;
  }
  std::array<char, protocol::kSlcanMaxLine> line{};
  emitCanLine(std::span<const char>(line).first(protocol::encodeSlcanFrame(f, line)));
  ++stats_.can_tx_frames;
}

void DeviceSimulator::reply(protocol::SlcanKind kind, std::uint8_t value) noexcept {
  std::array<char, protocol::kSlcanMaxLine> line{};
  emitCanLine(std::span<const char>(line).first(protocol::encodeSlcan(kind, value, line)));
}

std::size_t DeviceSimulator::readCan(std::span<std::uint8_t> out) noexcept {
  std::size_t n = 0;
  while (n < out.size() && can_out_.pop(out[n]))
    ++n;
  return n;
}

void DeviceSimulator::writeCan(std::span<const std::uint8_t> bytes) noexcept {
  while (!bytes.empty()) {
    const auto r = host_parser_.feed(bytes);
    bytes = bytes.subspan(r.consumed);
    if (r.message_ready) onHostMessage(host_parser_.message());
  }
}

void DeviceSimulator::onHostMessage(const protocol::SlcanMessage& m) noexcept {
  using protocol::SlcanKind;
  auto refuse = [&] {
    ++stats_.can_refused;
    reply(SlcanKind::kError);
  };
  switch (m.kind) {
    case SlcanKind::kFrame:
      if (!can_open_) {
        refuse();
      } else if (params_.faults.can_bus_off || chance(params_.faults.can_error_probability)) {
        // Refused: a controller off the bus sends nothing; an injected error refuses one frame.
        ++stats_.can_error_replies;
        error_since_status_ = true;
        reply(SlcanKind::kError);
      } else if (!bitrate_matches_) {
        // Queued and "sent" (z), but nobody on a bus at another bitrate acknowledges it: a
        // bus error the next F reports, and the drives never see the frame.
        error_since_status_ = true;
        reply(SlcanKind::kTxAck, m.frame.extended ? 1 : 0);
      } else {
        ++stats_.can_rx_frames;
        reply(SlcanKind::kTxAck, m.frame.extended ? 1 : 0);
        onHostFrame(m.frame);
      }
      break;
    case SlcanKind::kOpen:
    case SlcanKind::kListenOnly:
      if (can_open_) {
        refuse();
      } else {
        can_open_ = true;
        reply(SlcanKind::kOk);
      }
      break;
    case SlcanKind::kClose:
      if (!can_open_ && params_.slcan_strict_close) {
        refuse();  // strict Lawicel: there was no open channel to close
      } else {
        can_open_ = false;  // lenient: closing a closed channel is not an error
        reply(SlcanKind::kOk);
      }
      break;
    case SlcanKind::kBitrate:
      if (can_open_) {
        refuse();
      } else {
        bitrate_matches_ =
            m.value < protocol::kSlcanBitrates.size() &&
            protocol::kSlcanBitrates[m.value] == static_cast<std::uint32_t>(params_.can_bitrate);
        reply(SlcanKind::kOk);
      }
      break;
    case SlcanKind::kStatusRequest: {
      // Off the bus, or on a bus at another bitrate, the controller is error-passive and sees
      // only errors; the schedule's flags come on top.
      std::uint8_t flags = params_.faults.can_status_flags;
      if (error_since_status_) flags |= protocol::kSlcanBusError;
      if (params_.faults.can_bus_off || (can_open_ && !bitrate_matches_))
        flags |=
            protocol::kSlcanErrorPassive | protocol::kSlcanErrorWarning | protocol::kSlcanBusError;
      reply(SlcanKind::kStatusReply, flags);
      error_since_status_ = false;
      break;
    }
    case SlcanKind::kVersionRequest: {
      static constexpr char kVersion[] = "V1013\r";
      emitCanLine(std::span<const char>(kVersion, sizeof kVersion - 1));
      break;
    }
    case SlcanKind::kSerialRequest: {
      static constexpr char kSerial[] = "NWSIM\r";
      emitCanLine(std::span<const char>(kSerial, sizeof kSerial - 1));
      break;
    }
    case SlcanKind::kTimestampMode:
      if (m.value == 0)
        reply(SlcanKind::kOk);
      else
        refuse();  // this adapter does not time-stamp
      break;
    case SlcanKind::kOk:
      break;  // hosts send bare CRs to flush an adapter's line buffer
    case SlcanKind::kMalformed:
      ++stats_.can_malformed;
      reply(SlcanKind::kError);
      break;
    default:
      refuse();
      break;
  }
}

void DeviceSimulator::onHostFrame(const protocol::CanFrame& f) noexcept {
  if (protocol::WheelCommandFrame c; protocol::decode(f, c) == protocol::FrameError::kOk) {
    command_ = c.force_n;
    command_ns_ = walker_.nowNs();
    ++stats_.commands;
  } else if (protocol::HeartbeatFrame h; protocol::decode(f, h) == protocol::FrameError::kOk) {
    heartbeat_ns_ = walker_.nowNs();
    enable_ = h.enable;
    ++stats_.heartbeats;
  }
}

void DeviceSimulator::stepDrives() noexcept {
  const std::int64_t now = walker_.nowNs();
  const auto timeout = std::llround(params_.drive_timeout_s * 1e9);
  const bool heard = heartbeat_ns_ >= 0;
  const bool fresh =
      heard && now - heartbeat_ns_ <= timeout && command_ns_ >= 0 && now - command_ns_ <= timeout;
  protocol::DriveState next = protocol::DriveState::kDisabled;
  if (heard && !fresh) {
    next = protocol::DriveState::kFault;
  } else if (fresh && enable_) {
    next = protocol::DriveState::kEnabled;
  }
  if (next == protocol::DriveState::kFault && drive_state_ != protocol::DriveState::kFault) {
    ++stats_.drive_timeouts;
    drive_faults_ = protocol::kFaultCommandTimeout;
    for (std::uint8_t w = 1; w <= 4; ++w) {
      protocol::CanFrame f;
      protocol::encode(protocol::DriveFaultFrame{w, drive_faults_}, f);
      emitCanFrame(f);
    }
  }
  if (next != protocol::DriveState::kFault) drive_faults_ = 0;
  drive_state_ = next;
  walker_.command(next == protocol::DriveState::kEnabled ? command_ : Vec4::Zero());

  if (tick_ % feedback_every_ == 0) {
    const Plant& plant = walker_.plant();
    // Rim speed of each wheel along its drive axis: bᵢᵀ K(θ) Ẋ (the plant's true model).
    const Vec4 rim = plant.model().rimSpeeds(plant.state().velocity, plant.state().pose.z());
    // A frozen feedback (a drive's stuck encoder or firmware) repeats the onset's speeds.
    if (params_.faults.can_freeze && !frozen_) frozen_rim_ = rim;
    frozen_ = params_.faults.can_freeze;
    protocol::CanFrame f;
    protocol::encode(protocol::DriveFeedbackFrame{frozen_ ? frozen_rim_ : rim}, f);
    emitCanFrame(f);
  }
  if (tick_ % status_every_ == 0) {
    protocol::CanFrame f;
    protocol::encode(
        protocol::DriveStatusFrame{status_counter_++, drive_state_, drive_faults_,
                                   static_cast<std::uint8_t>(drive_faults_ ? 0x0F : 0)},
        f);
    emitCanFrame(f);
  }
}

}  // namespace walker::sim
