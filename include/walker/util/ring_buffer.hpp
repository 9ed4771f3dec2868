#pragma once
// Fixed-capacity FIFO for one thread (the simulator's sensor queues, histories). Storage is
// inside the object; pushing into a full buffer drops the oldest element and counts it, so a
// producer that outruns its consumer never grows memory and never loses data silently.
#include <array>
#include <cstddef>
#include <cstdint>

namespace walker::util {

template <typename T, std::size_t N>
class RingBuffer {
  static_assert(N > 0, "RingBuffer needs a positive capacity");

 public:
  static constexpr std::size_t capacity() noexcept { return N; }
  std::size_t size() const noexcept { return size_; }
  bool empty() const noexcept { return size_ == 0; }
  bool full() const noexcept { return size_ == N; }
  /// How many elements were overwritten because the buffer was full.
  std::uint64_t overwritten() const noexcept { return overwritten_; }

  void push(const T& v) noexcept {
    if (size_ == N) {
      head_ = (head_ + 1) % N;
      --size_;
      ++overwritten_;
    }
    data_[(head_ + size_) % N] = v;
    ++size_;
  }

  /// Removes the oldest element into `out`; false when empty.
  bool pop(T& out) noexcept {
    if (size_ == 0) return false;
    out = data_[head_];
    head_ = (head_ + 1) % N;
    --size_;
    return true;
  }

  /// i = 0 is the oldest element, size() − 1 the newest.
  const T& operator[](std::size_t i) const noexcept { return data_[(head_ + i) % N]; }
  const T& newest() const noexcept { return (*this)[size_ - 1]; }

  void clear() noexcept {
    head_ = 0;
    size_ = 0;
  }

 private:
  std::array<T, N> data_{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  std::uint64_t overwritten_ = 0;
};

}  // namespace walker::util
