#include "walker/control/walking_velocity_filter.hpp"

#include <stdexcept>
#include <string>

namespace walker::control {

WalkingVelocityFilter::WalkingVelocityFilter(std::size_t window) : window_(window) {
  if (window > kMaxWindow)
    throw std::invalid_argument(
        "active.decision.patient_velocity_window_s: " + std::to_string(window) +
        " samples exceed the filter's " + std::to_string(kMaxWindow));
  residuals_.fill(Vec3::Zero());
}

Vec3 WalkingVelocityFilter::update(const Vec3& measured, const Vec3& prescribed) noexcept {
  // Pass-through, and a non-finite sample is handed back untouched (its caller faults on it)
  // rather than poisoning the window's sum for the next W seconds.
  if (window_ <= 1 || !measured.allFinite() || !prescribed.allFinite()) return measured;
  const Vec3 residual = measured - prescribed;
  if (count_ == window_) sum_ -= residuals_[head_];
  residuals_[head_] = residual;
  sum_ += residual;
  count_ = count_ < window_ ? count_ + 1 : count_;
  head_ = head_ + 1 == window_ ? 0 : head_ + 1;
  if (head_ == 0) {  // once per window: the exact sum, so running-sum rounding never builds up
    sum_.setZero();
    for (std::size_t i = 0; i < count_; ++i)
      sum_ += residuals_[i];
  }
  return prescribed + sum_ / static_cast<double>(count_);
}

void WalkingVelocityFilter::reset() noexcept {
  count_ = 0;
  head_ = 0;
  sum_.setZero();
}

}  // namespace walker::control
