#pragma once
// IMU rate → model rate (400 Hz WitMotion/simulator or 200 Hz SisFall → 50 Hz) by averaging the
// samples of each model period: a boxcar anti-alias filter on a clock-aligned grid, robust to
// time-stamp jitter and to any input rate at or above the model rate. tools/fall/sisfall.py
// (block_average) is the same computation on a uniform recording from t = 0.
//
// Period k holds the samples with ⌊t / period⌋ = k. It is complete when the first sample of a
// later period arrives; then its average is emitted, once, plus once more for each empty period
// in between (the last average held across a short dropout, so the model keeps its rate). A
// dropout longer than `max_hold` periods, or time running backwards, is reported instead and the
// caller starts again.
#include <cstdint>

#include <Eigen/Core>

namespace walker::predict {

class ImuResampler {
 public:
  using Sample = Eigen::Matrix<double, 6, 1>;

  ImuResampler() = default;
  ImuResampler(std::int64_t period_ns, int max_hold) noexcept
      : period_ns_(period_ns), max_hold_(max_hold) {}

  enum class Status : std::uint8_t {
    kAbsorbed,   // added to the current period, nothing complete yet
    kEmitted,    // steps() model steps are due, each on average()
    kGap,        // a dropout longer than max_hold periods: the sample starts afresh
    kBackwards,  // older than the previous sample: refused, state unchanged
  };

  Status push(std::int64_t t_ns, const Sample& x) noexcept;
  void reset() noexcept;

  /// The completed period's average (valid after kEmitted).
  const Sample& average() const noexcept { return average_; }
  /// Model steps due after kEmitted: 1 + the empty periods held over.
  int steps() const noexcept { return steps_; }
  /// Time at which the emitted steps were decided: the arriving sample's time.
  std::int64_t emittedAt() const noexcept { return emitted_at_; }
  std::int64_t periodNs() const noexcept { return period_ns_; }

 private:
  static std::int64_t periodIndex(std::int64_t t_ns, std::int64_t period_ns) noexcept;
  void start(std::int64_t t_ns, std::int64_t index, const Sample& x) noexcept;

  std::int64_t period_ns_ = 20'000'000;
  int max_hold_ = 5;
  bool started_ = false;
  std::int64_t index_ = 0;  // current period
  std::int64_t last_t_ns_ = 0;
  Sample sum_ = Sample::Zero();
  int count_ = 0;
  Sample average_ = Sample::Zero();
  int steps_ = 0;
  std::int64_t emitted_at_ = 0;
};

}  // namespace walker::predict
