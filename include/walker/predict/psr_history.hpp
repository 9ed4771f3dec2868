#pragma once
// The fixed-capacity history of one PSR axis: the newest `length` pairs (x, y) as contiguous
// spans, oldest first, so that the neighbour scan reads plain arrays. Each sample is written
// twice, at i and i + Capacity ("double-mapped" ring), which makes every window of up to
// Capacity samples contiguous without copying. A pair with a non-finite value is dropped and
// counted: it never enters the history, so one bad sample cannot poison every later fit.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

namespace walker::predict {

template <std::size_t Capacity>
class PsrHistory {
  static_assert(Capacity >= 8, "a PSR history needs a few samples");

 public:
  static constexpr std::size_t capacity() noexcept { return Capacity; }

  /// Keeps at most `length` samples (clamped to [1, Capacity]); shortening forgets the oldest.
  void setLength(std::size_t length) noexcept {
    length_ = length < 1 ? 1 : (length > Capacity ? Capacity : length);
    if (size_ > length_) size_ = length_;
  }
  std::size_t length() const noexcept { return length_; }
  std::size_t size() const noexcept { return size_; }
  /// Pairs refused because x or y was NaN or infinite.
  std::uint64_t dropped() const noexcept { return dropped_; }

  /// Appends (x, y); false (and counted) when either is not finite.
  bool push(double x, double y) noexcept {
    if (!std::isfinite(x) || !std::isfinite(y)) {
      ++dropped_;
      return false;
    }
    x_[write_] = x;
    x_[write_ + Capacity] = x;
    y_[write_] = y;
    y_[write_ + Capacity] = y;
    write_ = (write_ + 1) % Capacity;
    if (size_ < length_) ++size_;
    return true;
  }

  std::span<const double> x() const noexcept { return window(x_); }
  std::span<const double> y() const noexcept { return window(y_); }

  void clear() noexcept { size_ = 0; }

 private:
  std::span<const double> window(const std::array<double, 2 * Capacity>& a) const noexcept {
    return std::span<const double>(a).subspan(write_ + Capacity - size_, size_);
  }

  std::array<double, 2 * Capacity> x_{};
  std::array<double, 2 * Capacity> y_{};
  std::size_t write_ = 0;
  std::size_t size_ = 0;
  std::size_t length_ = Capacity;
  std::uint64_t dropped_ = 0;
};

}  // namespace walker::predict
