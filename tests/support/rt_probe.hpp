#pragma once
// Counting what a real-time section must never do: make a system call (block, sleep, wait on a
// contended lock — a futex —, write a log line, touch a file or a socket) or take a lock at all
// (an uncontended pthread mutex or rwlock costs no system call, so it is counted separately).
//
// System calls are trapped by a seccomp filter (SECCOMP_RET_TRAP) on the calling thread: every
// call but clock_gettime (a vDSO read on x86-64; a real call only on clock sources without one),
// rt_sigreturn and exit traps into a SIGSYS handler that counts it, notes its number and makes it
// fail with ENOSYS instead of running. A seccomp filter cannot be removed, so the thread keeps
// it for the rest of its life: install it in a thread made for the measurement.
//
// Locks: pthread_mutex_lock / trylock and the pthread_rwlock lock calls are replaced (forwarding
// to glibc's own) and counted per thread while counting is on. Not in sanitizer builds, whose
// runtimes intercept them themselves (locksCounted() is false there).
#include <array>
#include <cstdint>
#include <string>

namespace walker::test {

struct RtProbeCounts {
  std::uint64_t syscalls = 0;   // trapped while counting
  std::uint64_t locks = 0;      // mutex / rwlock acquisitions while counting
  std::array<long, 8> first{};  // the first trapped system call numbers (see ausyscall)
};

/// Installs the filter on the calling thread. "" on success, else why it cannot (no seccomp,
/// not x86-64, a sanitizer build).
std::string trapSystemCalls();

/// Counting on the calling thread from now on (resets the counts).
void beginRtProbe() noexcept;
/// Counting off; what was counted since beginRtProbe().
RtProbeCounts endRtProbe() noexcept;

/// True when lock acquisitions are counted (not in sanitizer builds).
bool locksCounted() noexcept;

}  // namespace walker::test
