#pragma once
// A recorded chest-IMU track the simulated walker plays instead of its synthetic IMU
// (docs/simulator.md, "Recorded patients"): real samples — SisFall trials, in walkerd's case —
// already rotated into the walker's IMU sensor frame, i.e. what the WitMotion decoder would
// report, so that the daemon's own mounting transform ([fall] axis_map, mount_rpy_rad) takes
// them into the body frame exactly as eval-fall feeds the recording to the fall model.
//
// Stored at the recording's rate (float: a few hundred trials fit in memory) and resampled on
// reading by linear interpolation — the same values a table precomputed at the simulator's
// rate would hold, at half the memory for 200 → 400 Hz. Reading is an index and a blend: no
// allocation, so it runs in the simulator's per-tick path.
#include <array>
#include <cstdint>
#include <vector>

#include "walker/model/types.hpp"
#include "walker/msg/messages.hpp"

namespace walker::sim {

class RecordedImuTrack {
 public:
  /// Low-pass time constant of the gravity direction the roll/pitch estimate is taken from:
  /// long against a step (2 Hz gait sways are cut ~6×), short against a fall (~0.5–1 s).
  static constexpr double kAttitudeTauS = 0.5;

  /// `source`: consecutive samples at `source_rate_hz` in the recording sensor's axes (their
  /// t_ns is ignored: sample i is at i / source_rate_hz from the track's start; angle_rad too is
  /// ignored, SisFall has none). `sensor_from_source` rotates a vector from those axes into the
  /// walker's IMU sensor frame. The track is read at `rate_hz` (the simulator's IMU rate).
  /// Throws std::invalid_argument naming the problem (empty, non-finite sample i, bad rate, not
  /// a rotation).
  RecordedImuTrack(const std::vector<msg::ImuSample>& source, double source_rate_hz,
                   const Mat3& sensor_from_source, double rate_hz,
                   double attitude_tau_s = kAttitudeTauS);

  double rateHz() const noexcept { return rate_hz_; }
  double sourceRateHz() const noexcept { return source_rate_hz_; }
  std::size_t sourceSize() const noexcept { return rows_.size(); }
  /// Samples at rateHz() up to and including the last recorded one.
  std::int64_t size() const noexcept { return size_; }
  /// Time of the last recorded sample from the track's start (s).
  double durationS() const noexcept;

  /// Sample k at rateHz() (t_ns = k / rateHz()): accel (m/s²) and gyro (rad/s) interpolated
  /// linearly between the two recorded samples around it, sensor frame; angle_rad = roll and
  /// pitch of the low-passed gravity direction, yaw the integrated z rate (an estimate: see
  /// the .cpp). k < 0 gives the first sample, k ≥ size() holds the last one.
  msg::ImuSample sample(std::int64_t k) const noexcept;

 private:
  // accel xyz, gyro xyz, roll, pitch, unwrapped yaw: float halves the memory, and float's
  // 1e-7 relative resolution is far below the sensor's own noise.
  using Row = std::array<float, 9>;
  std::vector<Row> rows_;
  double source_rate_hz_;
  double rate_hz_;
  double source_per_sample_;  // source samples per output sample
  std::int64_t size_;
};

}  // namespace walker::sim
