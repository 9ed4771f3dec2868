// WitMotionDecoder on arbitrary byte streams (include/walker/protocol/witmotion.hpp). The first
// byte picks the configuration and how the stream is split into reads; the rest is the stream.
// Checked: every call makes progress; the samples and counters do not depend on how the stream
// was split; every sample is finite and inside the protocol's full scale, stamped with the time
// of its read; re-encoding a sample and decoding it gives it back (decoded values lie on the
// protocol's grid).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <span>
#include <vector>

#include "fuzz_check.hpp"
#include "walker/protocol/witmotion.hpp"

namespace {

using walker::msg::ImuSample;
using namespace walker::protocol;

constexpr double kDeg = std::numbers::pi / 180.0;

bool within(const walker::Vec3& v, double full_scale) {
  // int16 / 32768 · full scale: [−full, full).
  return v.allFinite() && (v.array() >= -full_scale).all() && (v.array() < full_scale).all();
}

bool same(const ImuSample& a, const ImuSample& b) {
  return a.t_ns == b.t_ns && a.accel_mps2 == b.accel_mps2 && a.gyro_rps == b.gyro_rps &&
         a.angle_rad == b.angle_rad;
}

bool same(const WitMotionCounters& a, const WitMotionCounters& b) {
  return a.bytes == b.bytes && a.frames == b.frames && a.checksum_errors == b.checksum_errors &&
         a.resyncs == b.resyncs && a.skipped_bytes == b.skipped_bytes &&
         a.ignored_frames == b.ignored_frames && a.samples == b.samples &&
         a.incomplete_samples == b.incomplete_samples && a.gaps == b.gaps;
}

void checkSample(const ImuSample& s, std::int64_t t_ns) {
  FUZZ_CHECK(s.t_ns == t_ns);
  FUZZ_CHECK(within(s.accel_mps2, kWitAccelFullScaleG * kStandardGravity));
  FUZZ_CHECK(within(s.gyro_rps, kWitGyroFullScaleDps * kDeg));
  FUZZ_CHECK(within(s.angle_rad, kWitAngleFullScaleDeg * kDeg));
}

// decode(encode(s)) == s for a decoded sample s.
void checkRoundTrip(const ImuSample& s, const WitMotionConfig& config) {
  std::array<std::uint8_t, kWitCycleMaxSize> bytes{};
  const std::size_t n = encodeWitMotionCycle(s, -1, bytes);
  WitMotionDecoder again(config);
  // A cycle ends when the next one starts: feed a second copy to complete the first.
  std::array<std::uint8_t, 2 * kWitCycleMaxSize> two{};
  std::copy_n(bytes.begin(), n, two.begin());
  std::copy_n(bytes.begin(), n, two.begin() + static_cast<std::ptrdiff_t>(n));
  std::span<const std::uint8_t> rest(two.data(), 2 * n);
  bool got = false;
  while (!rest.empty() && !got) {
    const auto r = again.feed(rest, s.t_ns);
    rest = rest.subspan(r.consumed);
    got = r.sample_ready;
  }
  FUZZ_CHECK(got);
  FUZZ_CHECK(same(again.sample(), s));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t mode = data[0];
  const std::span<const std::uint8_t> stream(data + 1, size - 1);
  WitMotionConfig config;
  config.require_angle = (mode & 0x01) != 0;
  config.rate_hz = (mode & 0x02) != 0 ? 200.0 : 400.0;
  const std::size_t chunk = 1 + (mode >> 2);  // 1..64 bytes per read

  // The whole stream in one read after another.
  WitMotionDecoder whole(config);
  std::vector<ImuSample> whole_samples;
  std::span<const std::uint8_t> rest = stream;
  while (!rest.empty()) {
    const auto r = whole.feed(rest, 1);
    FUZZ_CHECK(r.consumed > 0 && r.consumed <= rest.size());
    rest = rest.subspan(r.consumed);
    if (r.sample_ready) whole_samples.push_back(whole.sample());
  }
  FUZZ_CHECK(whole.counters().bytes == stream.size());
  FUZZ_CHECK(whole.counters().samples == whole_samples.size());

  // The same stream in reads of `chunk` bytes, each stamped with its own time.
  WitMotionDecoder split(config);
  std::size_t next = 0;
  std::int64_t read_no = 0;
  for (std::size_t at = 0; at < stream.size(); at += chunk) {
    ++read_no;
    rest = stream.subspan(at, std::min(chunk, stream.size() - at));
    while (!rest.empty()) {
      const auto r = split.feed(rest, read_no);
      FUZZ_CHECK(r.consumed > 0 && r.consumed <= rest.size());
      rest = rest.subspan(r.consumed);
      if (!r.sample_ready) continue;
      checkSample(split.sample(), read_no);
      FUZZ_CHECK(next < whole_samples.size());
      ImuSample s = split.sample();
      s.t_ns = 1;
      FUZZ_CHECK(same(s, whole_samples[next]));
      checkRoundTrip(split.sample(), config);
      ++next;
    }
  }
  FUZZ_CHECK(next == whole_samples.size());
  FUZZ_CHECK(same(split.counters(), whole.counters()));
  return 0;
}
