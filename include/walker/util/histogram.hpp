#pragma once
// Fixed-bucket latency histogram for the real-time loop's own timing (wake-up lateness, cycle
// compute time): record() is a few integer operations, allocation-free and noexcept; the whole
// histogram is a plain array of counters, trivially copyable, so the loop hands a snapshot to
// the non-real-time side by copying it (SeqLock, SpscQueue).
//
// Buckets are log-linear, as in HdrHistogram (Tene): every power of two of nanoseconds from
// 2^10 ns (1.024 µs) to 2^30 ns (1.074 s) is cut into kSubBuckets = 32 equal sub-buckets, so a
// bucket is never wider than 1/32 of its lower edge. Below 1.024 µs is one underflow bucket
// (negative values included: a clock that stepped back), at and above 2^30 ns one overflow
// bucket. With the edges at powers of two the bucket of a value is found with one count of
// leading zeros and two shifts — no division, no loop, no floating point.
//
// Error bound of percentile(p): the p-quantile by nearest rank (the ⌈p·n/100⌉-th smallest
// recorded value, q) is reported as the upper edge of the bucket holding it, capped at max().
// For 1.024 µs ≤ q < 1.074 s this gives q ≤ percentile(p) < q·(1 + 1/32), i.e. it overstates
// by less than 3.125 % and never understates. In the underflow bucket it reports
// min(1.024 µs, max()) (absolute error below 1.024 µs); in the overflow bucket max(), exact for
// p = 100 and an upper bound otherwise. min() and max() are always exact; mean() is exact up to
// double rounding (the sum is kept as an integer).
#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

namespace walker::util {

class LatencyHistogram {
 public:
  static constexpr int kSubBucketBits = 5;
  static constexpr std::int64_t kSubBuckets = std::int64_t{1} << kSubBucketBits;  // 32
  static constexpr int kLowestBits = 10;  // 2^10 ns = 1.024 µs: the first linear bucket
  static constexpr int kOctaves = 20;     // up to 2^30 ns = 1.074 s
  static constexpr std::int64_t kLowestNs = std::int64_t{1} << kLowestBits;
  static constexpr std::int64_t kHighestNs = kLowestNs << kOctaves;  // first overflowing value
  /// Underflow, kOctaves × kSubBuckets linear buckets, overflow.
  static constexpr std::size_t kBuckets = 2 + static_cast<std::size_t>(kOctaves * kSubBuckets);
  static constexpr std::size_t kUnderflow = 0;
  static constexpr std::size_t kOverflow = kBuckets - 1;

  /// One bucket: values v with lower_ns <= v < upper_ns (the under- and overflow buckets reach
  /// to the int64 limits).
  struct Bucket {
    std::int64_t lower_ns = 0;
    std::int64_t upper_ns = 0;
    std::uint64_t count = 0;
  };

  void record(std::int64_t ns) noexcept {
    ++counts_[bucketIndex(ns)];
    if (count_ == 0 || ns < min_) min_ = ns;
    if (count_ == 0 || ns > max_) max_ = ns;
    ++count_;
    sum_ = wrappingAdd(sum_, ns);
  }

  /// Adds `other`'s samples to this one (the same as recording them here).
  void merge(const LatencyHistogram& other) noexcept {
    if (other.count_ == 0) return;
    for (std::size_t i = 0; i < kBuckets; ++i)
      counts_[i] += other.counts_[i];
    min_ = count_ == 0 ? other.min_ : std::min(min_, other.min_);
    max_ = count_ == 0 ? other.max_ : std::max(max_, other.max_);
    count_ += other.count_;
    sum_ = wrappingAdd(sum_, other.sum_);
  }

  void reset() noexcept { *this = LatencyHistogram{}; }

  std::uint64_t count() const noexcept { return count_; }
  /// Exact smallest / largest value recorded; 0 when empty.
  std::int64_t min() const noexcept { return min_; }
  std::int64_t max() const noexcept { return max_; }
  /// Mean of the recorded values; 0 when empty.
  double mean() const noexcept {
    return count_ == 0 ? 0.0 : static_cast<double>(sum_) / static_cast<double>(count_);
  }

  /// Upper bound of the p-th percentile (p in [0, 100], nearest rank) with the error bound of the
  /// file comment; percentile(0) is min(), percentile(100) is max(), 0 when empty. Throws
  /// std::invalid_argument for p outside [0, 100] or NaN.
  std::int64_t percentile(double p) const {
    if (!(p >= 0.0 && p <= 100.0)) {
      std::array<char, 32> text{};
      const auto end = std::to_chars(text.data(), text.data() + text.size(), p).ptr;
      throw std::invalid_argument("percentile must be in [0, 100], got " +
                                  std::string(text.data(), end));
    }
    if (count_ == 0) return 0;
    if (p == 0.0) return min_;
    // Nearest rank: the smallest rank r with r >= p · n / 100 (1-based).
    const double exact_rank = p * static_cast<double>(count_) / 100.0;
    std::uint64_t rank = static_cast<std::uint64_t>(std::ceil(exact_rank));
    rank = std::clamp<std::uint64_t>(rank, 1, count_);
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < kBuckets; ++i) {
      seen += counts_[i];
      if (seen >= rank) return std::min(i == kOverflow ? max_ : upperEdge(i), max_);
    }
    return max_;  // not reached: the counts sum to count_
  }

  /// Bucket i (0 = underflow, kBuckets − 1 = overflow) with its edges and count.
  Bucket bucket(std::size_t i) const noexcept { return {lowerEdge(i), upperEdge(i), counts_[i]}; }

  /// Calls f(const Bucket&) for every bucket holding at least one value, lowest first.
  template <typename F>
  void forEachNonEmptyBucket(F&& f) const {
    for (std::size_t i = 0; i < kBuckets; ++i)
      if (counts_[i] != 0) f(bucket(i));
  }

  /// The bucket a value falls in.
  static constexpr std::size_t bucketIndex(std::int64_t ns) noexcept {
    if (ns < kLowestNs) return kUnderflow;
    if (ns >= kHighestNs) return kOverflow;
    // In units of the first octave's sub-bucket width (2^5 ns): w >= 32.
    const auto w = static_cast<std::uint64_t>(ns) >> (kLowestBits - kSubBucketBits);
    // 0 .. kOctaves − 1 (w >= 32; the max() only tells the static analyser so).
    const int octave = std::max(0, static_cast<int>(std::bit_width(w)) - 1 - kSubBucketBits);
    const auto sub = static_cast<std::int64_t>(w >> octave) - kSubBuckets;  // 0 .. 31
    return 1 + static_cast<std::size_t>(octave * kSubBuckets + sub);
  }

  static constexpr std::int64_t lowerEdge(std::size_t i) noexcept {
    if (i == kUnderflow) return std::numeric_limits<std::int64_t>::min();
    if (i == kOverflow) return kHighestNs;
    const auto linear = static_cast<std::int64_t>(i - 1);
    const std::int64_t octave = linear / kSubBuckets;
    const std::int64_t sub = linear % kSubBuckets;
    return (kSubBuckets + sub) << (octave + kLowestBits - kSubBucketBits);
  }

  static constexpr std::int64_t upperEdge(std::size_t i) noexcept {
    if (i == kOverflow) return std::numeric_limits<std::int64_t>::max();
    return lowerEdge(i + 1);
  }

 private:
  // Two's-complement addition without signed overflow (undefined behaviour): a sum that wrapped
  // would need 292 years of recorded nanoseconds, or a corrupt clock.
  static constexpr std::int64_t wrappingAdd(std::int64_t a, std::int64_t b) noexcept {
    return static_cast<std::int64_t>(static_cast<std::uint64_t>(a) + static_cast<std::uint64_t>(b));
  }

  std::array<std::uint64_t, kBuckets> counts_{};
  std::uint64_t count_ = 0;
  std::int64_t min_ = 0;
  std::int64_t max_ = 0;
  std::int64_t sum_ = 0;  // 2^63 ns is 292 years of summed latency
};

}  // namespace walker::util
