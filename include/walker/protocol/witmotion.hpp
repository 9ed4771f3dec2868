#pragma once
// The WitMotion standard serial protocol (WT901 / BWT901 / JY901 family; SPEC §9).
//
// Every packet is 11 bytes: 0x55, a type byte, four little-endian int16 values, and a checksum
// that is the low byte of the sum of the first 10 bytes. A device streams one "cycle" of
// packets per output period, in ascending type order: optionally 0x50 (time), then
// 0x51 acceleration (raw / 32768 · 16 g), 0x52 angular rate (raw / 32768 · 2000 °/s), 0x53 angle
// (raw / 32768 · 180°), and whatever else it is configured to send (0x54 magnetometer, ...).
//
// WitMotionDecoder is a byte-at-a-time state machine with an 11-byte window: it survives any
// byte stream (split packets, garbage, corruption) with fixed memory, resynchronises on the next
// 0x55 after a bad packet without discarding the bytes that may start a good one, and counts
// what it saw. It assembles one ImuSample per cycle from its packets and stamps it with the
// receipt time of the bytes that completed it. No I/O; the HAL feeds it whatever read() gave.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "walker/msg/messages.hpp"

namespace walker::protocol {

inline constexpr std::size_t kWitPacketSize = 11;
inline constexpr std::uint8_t kWitHeader = 0x55;

enum class WitPacket : std::uint8_t {
  kTime = 0x50,
  kAcceleration = 0x51,
  kAngularRate = 0x52,
  kAngle = 0x53,
  kMagnetic = 0x54,
};

// Full-scale ranges of the standard protocol.
inline constexpr double kWitAccelFullScaleG = 16.0;
inline constexpr double kWitGyroFullScaleDps = 2000.0;
inline constexpr double kWitAngleFullScaleDeg = 180.0;
inline constexpr double kStandardGravity = 9.80665;

struct WitMotionCounters {
  std::uint64_t bytes = 0;               // every byte fed
  std::uint64_t frames = 0;              // packets with a valid header, type and checksum
  std::uint64_t checksum_errors = 0;     // a packet at an expected boundary failed its checksum
  std::uint64_t resyncs = 0;             // times the decoder had to hunt for a packet boundary
  std::uint64_t skipped_bytes = 0;       // bytes discarded while hunting
  std::uint64_t ignored_frames = 0;      // valid packets of types not used here (0x54, ...)
  std::uint64_t samples = 0;             // complete samples delivered
  std::uint64_t incomplete_samples = 0;  // a cycle ended without one of its required packets
  std::uint64_t gaps = 0;  // samples missing between two cycles, by the device's time packets
  // Time packets earlier than the one before (the sensor's clock set back): no gap is counted
  // for them, and samples keep their receipt times, so nothing downstream sees the step.
  std::uint64_t time_backwards = 0;
};

struct WitMotionConfig {
  /// Nominal output rate; only used to recognise gaps from the device's time packets.
  double rate_hz = 400.0;
  /// Require the 0x53 angle packet for a sample (acceleration and angular rate always are).
  bool require_angle = true;
};

class WitMotionDecoder {
 public:
  explicit WitMotionDecoder(const WitMotionConfig& config = {}) noexcept;

  struct Result {
    std::size_t consumed = 0;   // bytes of the input used; feed the rest in the next call
    bool sample_ready = false;  // sample() holds a new sample
  };

  /// Consumes bytes until a sample completes or the input ends. `t_ns` is the receipt time of
  /// these bytes (the monotonic time read() returned them).
  Result feed(std::span<const std::uint8_t> bytes, std::int64_t t_ns) noexcept;

  /// The last completed sample.
  const msg::ImuSample& sample() const noexcept { return sample_; }
  const WitMotionCounters& counters() const noexcept { return counters_; }
  /// The device time (ms of the day) of the last sample's cycle; −1 when it had no 0x50 packet.
  std::int64_t deviceTimeMs() const noexcept { return sample_time_ms_; }
  /// Forgets a partial packet and cycle (after the port was reopened); counters stay.
  void restart() noexcept;

 private:
  bool handlePacket(std::int64_t t_ns) noexcept;  // true when a sample completed
  void startCycle() noexcept;
  void hunt() noexcept;  // drop the window's first byte, realign on the next 0x55

  WitMotionConfig config_;
  std::uint32_t required_;  // bit (type − 0x50) for each packet a sample needs
  std::array<std::uint8_t, kWitPacketSize> window_{};
  std::size_t fill_ = 0;
  bool in_sync_ = false;  // the previous packet was good: the next byte should be 0x55
  std::uint32_t have_ = 0;
  int last_type_ = -1;
  bool emitted_ = false;
  bool cycle_has_time_ = false;
  std::int64_t cycle_time_ms_ = 0;
  bool have_prev_time_ = false;
  std::int64_t prev_time_ms_ = 0;
  std::int64_t sample_time_ms_ = -1;
  msg::ImuSample assembling_;
  msg::ImuSample sample_;
  WitMotionCounters counters_;
};

/// Bytes of one encoded cycle: time (optional), acceleration, angular rate, angle.
inline constexpr std::size_t kWitCycleMaxSize = 4 * kWitPacketSize;

/// Encodes one sample as a device would send it (what walkersim emits): values quantised to the
/// protocol's int16 steps and saturated at full scale, angles wrapped to [−180°, 180°).
/// `device_time_ms` ≥ 0 adds a leading 0x50 time packet (milliseconds since midnight).
/// Returns the bytes written (33, or 44 with the time packet).
std::size_t encodeWitMotionCycle(const msg::ImuSample& sample, std::int64_t device_time_ms,
                                 std::span<std::uint8_t, kWitCycleMaxSize> out) noexcept;

/// Writes one packet (header, type, four values, checksum) into out[0..10].
void encodeWitMotionPacket(std::uint8_t type, const std::array<std::int16_t, 4>& values,
                           std::span<std::uint8_t, kWitPacketSize> out) noexcept;

}  // namespace walker::protocol
