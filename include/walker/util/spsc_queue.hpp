#pragma once
// Fixed-capacity hand-over between exactly one producer thread and one consumer thread without a
// lock (SPEC §2: the real-time loop and its non-real-time side talk only through such queues).
//
// Lamport's single-producer/single-consumer ring ("Proving the correctness of multiprocess
// programs", 1977) in its C++ memory-model form: the producer owns `tail_`, the consumer owns
// `head_`; each publishes its index with a release store and reads the other's with an acquire
// load, so a slot's contents are visible before the index that hands the slot over. Both
// indices count items since construction (64-bit, they never wrap in practice: 2^64 pushes at
// 1 GHz take 584 years) and are reduced modulo N only to address a slot, which is why N must be
// a power of two. Each side also keeps a private copy of the other's index and re-reads the
// shared one only when the copy says full (producer) or empty (consumer): in steady state a
// push or pop touches one shared cache line, not two.
//
// Wait-free on both sides: tryPush() and tryPop() finish in a bounded number of steps whatever
// the other thread does. A full queue refuses the push (it never blocks and never overwrites
// what the consumer has not read yet); the refusal is counted (refused()), so a producer that
// outruns its consumer loses data visibly, never silently.
//
// Storage is inside the object (no allocation); the producer's and the consumer's fields are on
// separate cache lines so the two threads do not false-share.
//
// The Probe parameter lets a test stop a push or a pop between its slot access and its index
// store (tests/util/test_spsc_queue.cpp makes the other thread try the queue there, so that a pop
// provably overlaps a push and a push a pop); the default one's empty functions compile to nothing.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace walker::util {

/// The production probe: no hooks.
struct SpscNoProbe {
  static void pushSlotWritten() noexcept {}  // producer: item in its slot, not yet handed over
  static void popSlotRead() noexcept {}      // consumer: item copied out, slot not yet freed
};

template <typename T, std::size_t N, typename Probe = SpscNoProbe>
class SpscQueue {
  // Items are copied by assignment inside the slot array. A type that owns no resource (a
  // trivial destructor: no heap, no handle) cannot allocate or block when copied — plain
  // structs and Eigen's fixed-size vectors qualify, std::string and std::vector do not.
  static_assert(std::is_trivially_destructible_v<T> && std::is_copy_assignable_v<T>,
                "SpscQueue items must own no resources (trivially destructible, copyable)");
  static_assert(N >= 2 && (N & (N - 1)) == 0, "SpscQueue capacity must be a power of two >= 2");
  static constexpr std::size_t kCacheLine = 64;
  static constexpr std::uint64_t kMask = N - 1;

 public:
  SpscQueue() noexcept = default;
  // The two threads hold references to one queue; a copy would be a different queue.
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  static constexpr std::size_t capacity() noexcept { return N; }

  /// Producer only. Copies `item` in; false (nothing stored, refused() counts it) when full.
  bool tryPush(const T& item) noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - producer_head_ == N) {
      producer_head_ = head_.load(std::memory_order_acquire);  // the consumer's frees
      if (tail - producer_head_ == N) {
        refused_.store(refused_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        return false;
      }
    }
    slots_[tail & kMask] = item;
    Probe::pushSlotWritten();
    tail_.store(tail + 1, std::memory_order_release);  // the slot before the index
    return true;
  }

  /// Consumer only. Moves the oldest item into `out`; false (out untouched) when empty.
  bool tryPop(T& out) noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head == consumer_tail_) {
      consumer_tail_ = tail_.load(std::memory_order_acquire);  // the producer's pushes
      if (head == consumer_tail_) return false;
    }
    out = slots_[head & kMask];
    Probe::popSlotRead();
    head_.store(head + 1, std::memory_order_release);  // the slot is read before it is freed
    return true;
  }

  /// Items in the queue at some instant during the call (exact when neither side is active).
  std::size_t sizeApprox() const noexcept {
    // head first: the tail read afterwards is at least as new, so the difference is >= 0.
    const std::uint64_t head = head_.load(std::memory_order_acquire);
    const std::uint64_t tail = tail_.load(std::memory_order_acquire);
    const std::uint64_t n = tail - head;
    return n > N ? N : static_cast<std::size_t>(n);
  }

  /// Items pushed / popped since construction; refused pushes (queue full). Any thread.
  std::uint64_t pushed() const noexcept { return tail_.load(std::memory_order_acquire); }
  std::uint64_t popped() const noexcept { return head_.load(std::memory_order_acquire); }
  std::uint64_t refused() const noexcept { return refused_.load(std::memory_order_relaxed); }

 private:
  // Producer's line: its index, its copy of the consumer's, its refusal count.
  alignas(kCacheLine) std::atomic<std::uint64_t> tail_{0};
  std::uint64_t producer_head_ = 0;
  std::atomic<std::uint64_t> refused_{0};
  // Consumer's line.
  alignas(kCacheLine) std::atomic<std::uint64_t> head_{0};
  std::uint64_t consumer_tail_ = 0;
  alignas(kCacheLine) std::array<T, N> slots_{};
};

}  // namespace walker::util
