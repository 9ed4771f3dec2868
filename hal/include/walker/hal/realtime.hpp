#pragma once
// Real-time set-up of the calling thread and its process (SPEC §10: "mlockall, pre-faulted
// stack, SCHED_FIFO priority, CPU affinity, degrading with a warning when not permitted").
//
// The steps, in the order they are applied, and what each protects the loop from:
//   1. memory lock  — mlockall(MCL_CURRENT | MCL_FUTURE), process-wide: no page of the daemon is
//                     swapped out, and later mappings are populated when they are made.
//   2. heap         — mallopt(M_TRIM_THRESHOLD, M_MMAP_MAX = 0) so glibc keeps freed memory and
//                     serves large blocks from its heap instead of fresh mmap()s, then N KiB are
//                     allocated, every page written, and freed: later allocations of the
//                     non-real-time threads (and the loop's start-up) reuse pages that are
//                     resident. (The calling thread's arena; process-wide mallopt settings.)
//   3. stack        — N KiB below the caller's frame are written once, so the loop's deepest
//                     call chain never takes a page fault growing the stack.
//   4. CPU affinity — the calling thread is pinned to the listed CPUs (isolate them from the
//                     rest with isolcpus= / systemd's CPUAffinity= for the other services).
//   5. SCHED_FIFO   — the calling thread gets the real-time priority last, so the set-up work
//                     above does not run at that priority.
// A step asked for but not permitted (no CAP_IPC_LOCK / too small RLIMIT_MEMLOCK, RLIMIT_RTPRIO
// 0 without CAP_SYS_NICE, a cpuset that excludes the CPUs, too little stack left, no memory)
// is skipped with exactly one warning naming the step, the reason and the remedy; the start
// never fails for it. A step not asked for (false / 0 / empty) is left alone, silently.
// Invalid options (a priority outside 1..99, a CPU this machine does not have) are a
// configuration error: checkRealtimeOptions() names it, setUpRealtime() throws it.
#include <cstddef>
#include <string>
#include <vector>

namespace walker::hal {

struct RealtimeOptions {
  bool lock_memory = true;
  std::size_t prefault_stack_kib = 512;  // 0: do not pre-fault the stack
  std::size_t prefault_heap_kib = 4096;  // 0: leave malloc and the heap alone
  int fifo_priority = 80;                // 1..99; 0: keep the normal scheduler
  std::vector<int> cpus;                 // empty: keep the inherited affinity
};

struct RealtimeReport {
  bool memory_locked = false;
  bool stack_prefaulted = false;
  bool heap_prefaulted = false;
  bool fifo = false;
  bool affinity = false;
  std::vector<std::string> warnings;  // one per step that was asked for and not permitted
};

/// "" when the options are valid, else what is wrong ("cpus: CPU 7 does not exist: this machine
/// has CPUs 0-3"; "fifo_priority: 120 is outside 1..99").
std::string checkRealtimeOptions(const RealtimeOptions& o);

/// Applies the steps above to the calling thread (and its process). Throws std::invalid_argument
/// with checkRealtimeOptions()'s message for invalid options; otherwise never throws for a step
/// that is not permitted (it is reported in the warnings). Not real-time itself: call it once,
/// from the thread that will run the loop, before the loop starts.
RealtimeReport setUpRealtime(const RealtimeOptions& o);

/// The CPUs this machine has (configured, online or not): 0 .. count − 1.
int configuredCpuCount() noexcept;

}  // namespace walker::hal
