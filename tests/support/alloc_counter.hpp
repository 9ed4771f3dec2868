#pragma once
// Counting heap allocations, to prove a real-time path allocates nothing.
//
// Linking walker_test_support into a test replaces the global operator new (every form) and —
// except in sanitizer builds, where the sanitizer owns malloc — malloc, calloc, realloc,
// posix_memalign, aligned_alloc and memalign, forwarding them to glibc's own allocator. While an
// AllocationCounter is alive, every allocation made by its thread is counted.
#include <cstdint>

namespace walker::test {

class AllocationCounter {
 public:
  AllocationCounter() noexcept;
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  /// Allocations by this thread since construction.
  std::uint64_t count() const noexcept;

 private:
  std::uint64_t start_;
  bool was_active_;
};

/// True when the C allocation functions are counted too (not only operator new).
bool countsMalloc() noexcept;

}  // namespace walker::test
