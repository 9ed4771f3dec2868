#pragma once
// Hand-over of a small value from one non-real-time writer to a real-time reader without a
// lock: a sequence lock (Lamport's "concurrent reading and writing"; the C++ memory-model form
// of Boehm, "Can seqlocks get along with programming language memory models?", MSPC 2012).
//
// The writer makes the sequence number odd, stores the value, makes it even again. A reader
// copies the value between two reads of the sequence number and keeps the copy only if both
// reads saw the same even number, so it never uses a half-written value. The payload is held
// as relaxed atomic 64-bit words, which keeps the concurrent copy free of data races in the
// language's sense (no undefined behaviour), not only in practice; the ordering comes from the
// two fences. (ThreadSanitizer does not model fences, so it cannot prove the ordering; the
// test with a real writer thread checks that no torn value is ever accepted.)
//
// The real-time side calls tryLoad(): one attempt, wait-free, a false return (a store was in
// progress, which with a writer every few seconds is rare) means "keep what you have and try
// next cycle" — the loop never spins. One writer thread at a time. read() is the same attempt
// saying why it failed, for the tests that count contended reads.
//
// The Probe parameter lets a test stop a store or a load halfway (tests/util/test_seqlock.cpp
// hands over between its threads there, so that a read provably overlaps a store); the default
// one's empty inline functions compile to nothing.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace walker::util {

/// What one read attempt found.
enum class SeqLockRead {
  kComplete,         // a whole value, from one store
  kStoreInProgress,  // the sequence was odd: a store had begun and not finished
  kOverwritten,      // a store began during the copy: the copy may be torn and is dropped
};

/// The production probe: no hooks.
struct SeqLockNoProbe {
  static void storeOpen() noexcept {}    // writer: sequence odd, no word written yet
  static void loadHalfway() noexcept {}  // reader: half the words copied
};

template <typename T, typename Probe = SeqLockNoProbe>
class SeqLock {
  static_assert(std::is_trivially_copyable_v<T>, "SeqLock copies its value bytewise");
  static_assert(sizeof(T) <= 4096, "SeqLock is for small values (parameters, snapshots)");
  static constexpr std::size_t kWords =
      (sizeof(T) + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t);

 public:
  explicit SeqLock(const T& initial = T{}) noexcept { store(initial); }
  SeqLock(const SeqLock&) = delete;
  SeqLock& operator=(const SeqLock&) = delete;

  /// Writer: publishes `value` (wait-free; one writer at a time).
  void store(const T& value) noexcept {
    std::array<std::uint64_t, kWords> words{};
    std::memcpy(words.data(), &value, sizeof(T));
    const std::uint64_t s = sequence_.load(std::memory_order_relaxed);
    sequence_.store(s + 1, std::memory_order_relaxed);    // odd: a store is in progress
    std::atomic_thread_fence(std::memory_order_release);  // … ordered before the data
    Probe::storeOpen();
    for (std::size_t i = 0; i < kWords; ++i)
      data_[i].store(words[i], std::memory_order_relaxed);
    sequence_.store(s + 2, std::memory_order_release);  // even: the data is complete
  }

  /// Reader: one attempt. True with `out` set to a complete value; false (out untouched) when a
  /// store overlapped. `version`, when given, receives the number of stores that value is from.
  bool tryLoad(T& out, std::uint64_t* version = nullptr) const noexcept {
    return read(out, version) == SeqLockRead::kComplete;
  }

  /// tryLoad() that says why it failed (out untouched unless kComplete).
  SeqLockRead read(T& out, std::uint64_t* version = nullptr) const noexcept {
    const std::uint64_t s0 = sequence_.load(std::memory_order_acquire);
    if ((s0 & 1U) != 0) return SeqLockRead::kStoreInProgress;
    std::array<std::uint64_t, kWords> words{};
    for (std::size_t i = 0; i < kWords; ++i) {
      if (i == kWords / 2) Probe::loadHalfway();  // with the empty hook, no test at all
      words[i] = data_[i].load(std::memory_order_relaxed);
    }
    std::atomic_thread_fence(std::memory_order_acquire);  // the data before the re-check
    if (sequence_.load(std::memory_order_relaxed) != s0) return SeqLockRead::kOverwritten;
    std::memcpy(static_cast<void*>(&out), words.data(), sizeof(T));  // trivially copyable
    if (version != nullptr) *version = s0 / 2;
    return SeqLockRead::kComplete;
  }

  /// Stores completed so far (the constructor's counts as the first).
  std::uint64_t version() const noexcept { return sequence_.load(std::memory_order_acquire) / 2; }

 private:
  std::atomic<std::uint64_t> sequence_{0};
  std::array<std::atomic<std::uint64_t>, kWords> data_{};
};

}  // namespace walker::util
