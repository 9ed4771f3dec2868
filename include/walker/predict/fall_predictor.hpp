#pragma once
// The fall predictor the control loop calls once per IMU sample (SPEC §2 step 1, §4):
//
//   ImuSample (sensor axes) → mounting rotation into the body frame → validity check →
//   resampling to the model rate → FallFeatures → normalisation → FallNetwork step(s) →
//   two FallAlarms on the same P: FALL_PREDICTED (FALL_GUARD's operating point) and CAUTION's
//   (a lower threshold, issue 21)
//
// push() is noexcept, allocation-free and bounded (at most 1 + max hold model steps). Bad input
// is a value, not an exception: a NaN/Inf or physically impossible sample, or time running
// backwards, returns kInvalidInput and resets the predictor (network state, resampler, alarm), so
// that the next good sample starts from the state training starts from; a dropout longer than
// max_gap_s returns kGapReset the same way. The probability is never NaN: it is 0 after a reset
// until the first model step.
#include <cstdint>
#include <limits>
#include <string>

#include "walker/model/types.hpp"
#include "walker/msg/messages.hpp"
#include "walker/predict/fall_alarm.hpp"
#include "walker/predict/fall_model.hpp"
#include "walker/predict/imu_resampler.hpp"

namespace walker::predict {

struct FallPredictorConfig {
  Mat3 body_from_sensor = Mat3::Identity();  // imu_mounting.hpp
  double max_gap_s = 0.1;  // longer dropouts reset the predictor; shorter ones hold the input
  std::string validate() const;
};

enum class FallStatus : std::uint8_t {
  kAbsorbed,      // the sample went into the current model period; no new step
  kStepped,       // one or more model steps ran; probability and alarm are new
  kInvalidInput,  // NaN/Inf, out of range or time backwards: refused, predictor reset
  kGapReset,      // dropout longer than max_gap_s: predictor reset, this sample starts afresh
};
const char* toString(FallStatus s) noexcept;

struct FallUpdate {
  FallStatus status = FallStatus::kAbsorbed;
  int steps = 0;               // model steps run on this sample
  float probability = 0.0F;    // P(fall imminent) after the latest step
  bool alarm = false;          // FALL_PREDICTED
  bool onset = false;          // the alarm was raised on this sample
  bool caution = false;        // P at CAUTION's operating point
  bool caution_onset = false;  // it was raised on this sample
  std::int64_t t_ns = 0;       // the sample's time
};

struct FallCounters {
  std::uint64_t samples = 0;
  std::uint64_t steps = 0;
  std::uint64_t invalid_samples = 0;
  std::uint64_t gap_resets = 0;
  std::uint64_t held_steps = 0;  // model steps run on a held input across a short dropout
  std::uint64_t alarms = 0;
  std::uint64_t caution_alarms = 0;
};

class FallPredictor {
 public:
  /// Validates the model against this build's sizes and the configuration; throws
  /// std::invalid_argument naming the problem (start-up, never on the real-time path).
  FallPredictor(const FallModel& model, const FallPredictorConfig& config);

  FallUpdate push(const msg::ImuSample& sample) noexcept;
  /// Back to the start-of-sequence state (counters kept).
  void reset() noexcept;

  const FallCounters& counters() const noexcept { return counters_; }
  float probability() const noexcept { return net_.probability(); }
  bool alarmActive() const noexcept { return alarm_.active(); }
  bool cautionActive() const noexcept { return caution_.active(); }
  /// The trunk's tilt from vertical (rad) as the model's tilt channel computes it (body frame,
  /// after the mounting rotation; fall_features.hpp); NaN until the first step after a reset.
  double tilt() const noexcept { return tilt_; }
  double rateHz() const noexcept { return rate_hz_; }
  const FallAlarm& alarm() const noexcept { return alarm_; }
  const FallAlarm& caution() const noexcept { return caution_; }

  /// Largest |component| accepted: beyond ±50 g and ±100 rad/s no IMU of this class reports a
  /// reading, so such a sample is a decoding or device fault (WitMotion: ±16 g, ±2000 °/s).
  static constexpr double kMaxAccelMps2 = 50.0 * 9.80665;
  static constexpr double kMaxRateRps = 100.0;

 private:
  void restart() noexcept;  // reset() but the resampler (after a gap it restarts by itself)

  ShippedFallNetwork net_;
  ImuResampler resampler_;
  FallFeatures features_;
  FallAlarm alarm_;
  FallAlarm caution_;
  double tilt_ = std::numeric_limits<double>::quiet_NaN();
  Mat3 body_from_sensor_;
  FallFeatures::Channels mean_;
  FallFeatures::Channels std_;
  double rate_hz_;
  FallCounters counters_;
};

}  // namespace walker::predict
