#include "walker/predict/imu_resampler.hpp"

namespace walker::predict {

std::int64_t ImuResampler::periodIndex(std::int64_t t_ns, std::int64_t period_ns) noexcept {
  // Floor division, so that clocks before their epoch (negative times) bin the same way.
  const std::int64_t q = t_ns / period_ns;
  return (t_ns % period_ns != 0 && t_ns < 0) ? q - 1 : q;
}

void ImuResampler::start(std::int64_t t_ns, std::int64_t index, const Sample& x) noexcept {
  started_ = true;
  index_ = index;
  last_t_ns_ = t_ns;
  sum_ = x;
  count_ = 1;
}

ImuResampler::Status ImuResampler::push(std::int64_t t_ns, const Sample& x) noexcept {
  steps_ = 0;
  const std::int64_t k = periodIndex(t_ns, period_ns_);
  if (!started_) {
    start(t_ns, k, x);
    return Status::kAbsorbed;
  }
  if (t_ns < last_t_ns_) return Status::kBackwards;
  if (k == index_) {
    sum_ += x;
    ++count_;
    last_t_ns_ = t_ns;
    return Status::kAbsorbed;
  }
  const std::int64_t empty = k - index_ - 1;
  if (empty > max_hold_) {
    start(t_ns, k, x);
    return Status::kGap;
  }
  average_ = sum_ / static_cast<double>(count_);
  steps_ = 1 + static_cast<int>(empty);
  emitted_at_ = t_ns;
  start(t_ns, k, x);
  return Status::kEmitted;
}

void ImuResampler::reset() noexcept {
  started_ = false;
  sum_.setZero();
  count_ = 0;
  steps_ = 0;
}

}  // namespace walker::predict
