#include "walker/protocol/witmotion.hpp"

#include <cmath>
#include <numbers>

#include "walker/protocol/bytes.hpp"

namespace walker::protocol {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kAccelScale = kWitAccelFullScaleG * kStandardGravity / 32768.0;  // m/s² per LSB
constexpr double kGyroScale = kWitGyroFullScaleDps * kDegToRad / 32768.0;         // rad/s per LSB
constexpr double kAngleScale = kWitAngleFullScaleDeg * kDegToRad / 32768.0;       // rad per LSB
constexpr std::int64_t kMsPerDay = 86400000;

constexpr std::uint32_t bit(WitPacket p) noexcept {
  return 1U << (static_cast<unsigned>(p) - 0x50U);
}

bool knownType(std::uint8_t type) noexcept {
  return type >= 0x50 && type <= 0x5F;
}

std::uint8_t checksum(std::span<const std::uint8_t> first10) noexcept {
  unsigned sum = 0;
  for (const std::uint8_t b : first10)
    sum += b;
  return static_cast<std::uint8_t>(sum & 0xFFU);
}

Vec3 scaled(std::span<const std::uint8_t> packet, double scale) noexcept {
  return {getI16(packet, 2) * scale, getI16(packet, 4) * scale, getI16(packet, 6) * scale};
}

}  // namespace

WitMotionDecoder::WitMotionDecoder(const WitMotionConfig& config) noexcept
    : config_(config),
      required_(bit(WitPacket::kAcceleration) | bit(WitPacket::kAngularRate) |
                (config.require_angle ? bit(WitPacket::kAngle) : 0U)) {}

void WitMotionDecoder::restart() noexcept {
  fill_ = 0;
  in_sync_ = false;
  startCycle();
  last_type_ = -1;
  have_prev_time_ = false;
}

void WitMotionDecoder::startCycle() noexcept {
  have_ = 0;
  emitted_ = false;
  cycle_has_time_ = false;
  assembling_ = msg::ImuSample{};
}

WitMotionDecoder::Result WitMotionDecoder::feed(std::span<const std::uint8_t> bytes,
                                                std::int64_t t_ns) noexcept {
  std::size_t i = 0;
  while (i < bytes.size()) {
    const std::uint8_t b = bytes[i++];
    ++counters_.bytes;
    if (fill_ == 0 && b != kWitHeader) {
      // Not a packet start: either garbage or the tail of a packet we joined in the middle.
      if (in_sync_) ++counters_.resyncs;
      in_sync_ = false;
      ++counters_.skipped_bytes;
      continue;
    }
    window_[fill_++] = b;
    if (fill_ < kWitPacketSize) continue;

    const std::span<const std::uint8_t> packet(window_);
    if (knownType(packet[1]) && checksum(packet.first(10)) == packet[10]) {
      ++counters_.frames;
      in_sync_ = true;
      fill_ = 0;
      if (handlePacket(t_ns)) return {i, true};
    } else {
      // A boundary we expected failed: count it once; while hunting, failed candidates are
      // just misaligned bytes.
      if (in_sync_) {
        ++counters_.checksum_errors;
        ++counters_.resyncs;
      }
      in_sync_ = false;
      hunt();
    }
  }
  return {i, false};
}

void WitMotionDecoder::hunt() noexcept {
  // The candidate was not a packet, but a real one may start inside it: keep everything from
  // the next 0x55 on.
  std::size_t k = 1;
  while (k < fill_ && window_[k] != kWitHeader)
    ++k;
  counters_.skipped_bytes += k;
  for (std::size_t j = k; j < fill_; ++j)
    window_[j - k] = window_[j];
  fill_ -= k;
}

bool WitMotionDecoder::handlePacket(std::int64_t t_ns) noexcept {
  const std::span<const std::uint8_t> p(window_);
  const int type = p[1];
  // Types ascend within a cycle; a type that does not ascend starts the next one.
  if (last_type_ >= 0 && type <= last_type_) {
    if (!emitted_ && have_ != 0) ++counters_.incomplete_samples;
    startCycle();
  }
  last_type_ = type;
  switch (static_cast<WitPacket>(type)) {
    case WitPacket::kTime: {
      // YY MM DD hh mm ss, then milliseconds (u16): only the time of day matters for gaps.
      const std::int64_t ms =
          ((static_cast<std::int64_t>(p[5]) * 60 + p[6]) * 60 + p[7]) * 1000 + getU16(p, 8);
      cycle_has_time_ = true;
      cycle_time_ms_ = ms;
      break;
    }
    case WitPacket::kAcceleration:
      assembling_.accel_mps2 = scaled(p, kAccelScale);
      break;
    case WitPacket::kAngularRate:
      assembling_.gyro_rps = scaled(p, kGyroScale);
      break;
    case WitPacket::kAngle:
      assembling_.angle_rad = scaled(p, kAngleScale);
      break;
    default:
      ++counters_.ignored_frames;
      return false;
  }
  have_ |= 1U << (type - 0x50);
  if (emitted_ || (have_ & required_) != required_) return false;

  emitted_ = true;
  assembling_.t_ns = t_ns;
  sample_ = assembling_;
  ++counters_.samples;
  sample_time_ms_ = cycle_has_time_ ? cycle_time_ms_ : -1;
  if (cycle_has_time_) {
    if (have_prev_time_) {
      // The step on the day's clock, in (−12 h, +12 h]: across midnight a forward step wraps
      // (23:59:59.998 → 00:00:00.000 is +2 ms); a step back is the sensor's clock set back,
      // not a day of lost samples.
      std::int64_t d = ((cycle_time_ms_ - prev_time_ms_) % kMsPerDay + kMsPerDay) % kMsPerDay;
      if (d > kMsPerDay / 2) d -= kMsPerDay;
      if (d < 0) {
        ++counters_.time_backwards;
      } else if (config_.rate_hz > 0.0) {
        const double periods = static_cast<double>(d) * config_.rate_hz / 1000.0;
        if (periods > 1.5) counters_.gaps += static_cast<std::uint64_t>(std::lround(periods) - 1);
      }
    }
    have_prev_time_ = true;
    prev_time_ms_ = cycle_time_ms_;
  }
  return true;
}

void encodeWitMotionPacket(std::uint8_t type, const std::array<std::int16_t, 4>& values,
                           std::span<std::uint8_t, kWitPacketSize> out) noexcept {
  out[0] = kWitHeader;
  out[1] = type;
  for (std::size_t i = 0; i < 4; ++i)
    putI16(out, 2 + 2 * i, values[i]);
  out[10] = checksum(std::span<const std::uint8_t>(out).first(10));
}

std::size_t encodeWitMotionCycle(const msg::ImuSample& s, std::int64_t device_time_ms,
                                 std::span<std::uint8_t, kWitCycleMaxSize> out) noexcept {
  std::size_t n = 0;
  auto packet = [&](WitPacket type, const std::array<std::int16_t, 4>& v) {
    encodeWitMotionPacket(static_cast<std::uint8_t>(type), v,
                          out.subspan(n).first<kWitPacketSize>());
    n += kWitPacketSize;
  };
  auto q = [](const Vec3& v, double scale, std::int16_t extra) {
    return std::array<std::int16_t, 4>{quantizeI16(v.x(), scale), quantizeI16(v.y(), scale),
                                       quantizeI16(v.z(), scale), extra};
  };
  if (device_time_ms >= 0) {
    const std::int64_t t = device_time_ms % kMsPerDay;
    const auto hh = static_cast<std::uint16_t>(t / 3600000);
    const auto mm = static_cast<std::uint16_t>(t / 60000 % 60);
    const auto ss = static_cast<std::uint16_t>(t / 1000 % 60);
    const auto ms = static_cast<std::uint16_t>(t % 1000);
    // 2024-01-01: the date is not used by anyone; the time of day numbers the cycles.
    packet(WitPacket::kTime,
           {static_cast<std::int16_t>(24 | (1 << 8)), static_cast<std::int16_t>(1 | (hh << 8)),
            static_cast<std::int16_t>(mm | (ss << 8)), static_cast<std::int16_t>(ms)});
  }
  Vec3 angle_deg;
  for (int k = 0; k < 3; ++k) {
    // Wrap to [−180°, 180°): +180° does not fit the int16 range.
    const double a = std::remainder(s.angle_rad[k] / kDegToRad, 360.0);
    angle_deg[k] = a >= 180.0 ? a - 360.0 : a;
  }
  packet(WitPacket::kAcceleration, q(s.accel_mps2, kAccelScale, 2500));  // 25.00 °C
  packet(WitPacket::kAngularRate, q(s.gyro_rps, kGyroScale, 0));
  packet(WitPacket::kAngle, q(angle_deg, kWitAngleFullScaleDeg / 32768.0, 0));
  return n;
}

}  // namespace walker::protocol
