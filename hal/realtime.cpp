#include "walker/hal/realtime.hpp"

#include <alloca.h>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "walker/hal/io_result.hpp"

namespace walker::hal {

namespace {

// Room left below the pre-faulted stack for the pre-fault function itself, signal delivery
// and the libc calls made after it: asking for more than the stack minus this is refused.
constexpr std::size_t kStackMarginBytes = std::size_t{64} * 1024;
constexpr std::size_t kMaxPrefaultKib = std::numeric_limits<std::size_t>::max() / 1024;

std::size_t pageSize() noexcept {
  const long p = sysconf(_SC_PAGESIZE);
  return p > 0 ? static_cast<std::size_t>(p) : 4096;
}

std::string errorText(int error) {
  return errnoText(error);  // names a system-call filter behind an EPERM
}

std::string limitText(int resource) {
  rlimit r{};
  if (getrlimit(resource, &r) != 0) return "unknown";
  if (r.rlim_cur == RLIM_INFINITY) return "unlimited";
  return std::to_string(r.rlim_cur);
}

/// "0-3,6" for {0, 1, 2, 3, 6}.
std::string cpuListText(std::vector<int> cpus) {
  std::sort(cpus.begin(), cpus.end());
  cpus.erase(std::unique(cpus.begin(), cpus.end()), cpus.end());
  std::string out;
  for (std::size_t i = 0; i < cpus.size();) {
    std::size_t j = i;
    while (j + 1 < cpus.size() && cpus[j + 1] == cpus[j] + 1)
      ++j;
    if (!out.empty()) out += ',';
    out += std::to_string(cpus[i]);
    if (j > i) out += '-' + std::to_string(cpus[j]);
    i = j + 1;
  }
  return out.empty() ? "none" : out;
}

std::vector<int> cpusOf(const cpu_set_t& set) {
  std::vector<int> cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  return cpus;
}

// --- the steps: each returns "" when done, else its one warning ---------------------------

std::string lockMemory() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) return "";
  const int error = errno;
  return "memory lock: mlockall(MCL_CURRENT|MCL_FUTURE) failed: " + errorText(error) +
         " (RLIMIT_MEMLOCK is " + limitText(RLIMIT_MEMLOCK) +
         " bytes without CAP_IPC_LOCK; set LimitMEMLOCK=infinity in the unit): pages may be "
         "paged out or faulted in on the real-time path";
}

std::string prefaultHeap(std::size_t kib) {
  // Never give freed memory back to the kernel, never serve a block from its own mmap():
  // both would make a later allocation fault fresh pages in again.
  if (mallopt(M_TRIM_THRESHOLD, -1) != 1 || mallopt(M_MMAP_MAX, 0) != 1)
    return "heap pre-fault: mallopt(M_TRIM_THRESHOLD / M_MMAP_MAX) refused: heap not "
           "pre-faulted";
  const std::size_t bytes = kib * 1024;
  auto* block = static_cast<volatile unsigned char*>(std::malloc(bytes));
  if (block == nullptr) {
    const int error = errno;
    return "heap pre-fault: could not allocate " + std::to_string(kib) +
           " KiB: " + errorText(error) + " (RLIMIT_AS is " + limitText(RLIMIT_AS) +
           " bytes, RLIMIT_DATA " + limitText(RLIMIT_DATA) + "): heap not pre-faulted";
  }
  const std::size_t page = pageSize();
  for (std::size_t i = 0; i < bytes; i += page)
    block[i] = 1;
  std::free(const_cast<unsigned char*>(block));
  return "";
}

/// Writes one byte per page of `bytes` of fresh stack below the caller's frame. Not inlined, so
/// the alloca()'d area is this frame's and is released on return, its pages staying resident.
[[gnu::noinline]] void touchStack(std::size_t bytes) noexcept {
  // alloca: the size is a run-time option, and a stack area of that size is exactly what is
  // wanted; the caller has checked that the thread's stack holds it.
  // cppcheck-suppress allocaCalled
  auto* area = static_cast<volatile unsigned char*>(alloca(bytes));
  const std::size_t page = pageSize();
  // From the top (next to the stack already in use) down, the way the stack grows.
  for (std::size_t offset = page; offset <= bytes; offset += page)
    area[bytes - offset] = 0;
  area[0] = 0;
}

std::string prefaultStack(std::size_t kib) {
  const std::size_t bytes = kib * 1024;
  pthread_attr_t attr;
  if (pthread_getattr_np(pthread_self(), &attr) != 0)
    return "stack pre-fault: the thread's stack bounds are unknown (pthread_getattr_np): stack "
           "not pre-faulted";
  void* lowest = nullptr;
  std::size_t size = 0;
  const int error = pthread_attr_getstack(&attr, &lowest, &size);
  pthread_attr_destroy(&attr);
  if (error != 0)
    return "stack pre-fault: the thread's stack bounds are unknown: " + errorText(error) +
           ": stack not pre-faulted";
  const char here = 0;
  const auto remaining = static_cast<std::size_t>(reinterpret_cast<std::uintptr_t>(&here) -
                                                  reinterpret_cast<std::uintptr_t>(lowest));
  if (bytes + kStackMarginBytes > remaining)
    return "stack pre-fault: " + std::to_string(kib) + " KiB asked for but only " +
           std::to_string(remaining / 1024) +
           " KiB of this thread's stack remain (64 KiB are kept in reserve): stack not "
           "pre-faulted; give the thread a larger stack (its attributes; ulimit -s / "
           "LimitSTACK= for the main thread)";
  touchStack(bytes);
  return "";
}

std::string pinToCpus(const std::vector<int>& cpus) {
  cpu_set_t before;
  CPU_ZERO(&before);
  const bool know_before = pthread_getaffinity_np(pthread_self(), sizeof before, &before) == 0;
  cpu_set_t wanted;
  CPU_ZERO(&wanted);
  for (const int c : cpus)
    CPU_SET(c, &wanted);
  const std::string allowed = know_before ? cpuListText(cpusOf(before)) : "unknown";
  const int error = pthread_setaffinity_np(pthread_self(), sizeof wanted, &wanted);
  if (error != 0)
    return "CPU affinity " + cpuListText(cpus) + ": " + errorText(error) +
           " (this thread may run on CPUs " + allowed +
           "; a cpuset or the unit's CPUAffinity= excludes the CPUs asked for): affinity left "
           "as inherited";
  // A cpuset that allows only some of the CPUs narrows the mask silently: say so.
  cpu_set_t granted;
  CPU_ZERO(&granted);
  if (pthread_getaffinity_np(pthread_self(), sizeof granted, &granted) == 0 &&
      !CPU_EQUAL(&granted, &wanted))
    return "CPU affinity " + cpuListText(cpus) + ": only CPUs " + cpuListText(cpusOf(granted)) +
           " granted (a cpuset or the unit's CPUAffinity= excludes the others)";
  return "";
}

std::string runFifo(int priority) {
  sched_param param{};
  param.sched_priority = priority;
  const int error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (error == 0) return "";
  return "SCHED_FIFO priority " + std::to_string(priority) + ": " + errorText(error) +
         " (RLIMIT_RTPRIO is " + limitText(RLIMIT_RTPRIO) +
         " without CAP_SYS_NICE; set LimitRTPRIO= in the unit): running under the normal "
         "time-sharing scheduler";
}

}  // namespace

int configuredCpuCount() noexcept {
  const long n = sysconf(_SC_NPROCESSORS_CONF);
  return static_cast<int>(std::clamp<long>(n, 1, CPU_SETSIZE));
}

std::string checkRealtimeOptions(const RealtimeOptions& o) {
  const int lo = sched_get_priority_min(SCHED_FIFO);
  const int hi = sched_get_priority_max(SCHED_FIFO);
  if (o.fifo_priority != 0 && (o.fifo_priority < lo || o.fifo_priority > hi))
    return "fifo_priority: " + std::to_string(o.fifo_priority) + " is outside " +
           std::to_string(lo) + ".." + std::to_string(hi) + " (0 keeps the normal scheduler)";
  if (o.prefault_stack_kib > kMaxPrefaultKib)
    return "prefault_stack_kib: " + std::to_string(o.prefault_stack_kib) + " KiB is too large";
  if (o.prefault_heap_kib > kMaxPrefaultKib)
    return "prefault_heap_kib: " + std::to_string(o.prefault_heap_kib) + " KiB is too large";
  const int count = configuredCpuCount();
  for (const int c : o.cpus)
    if (c < 0 || c >= count)
      return "cpus: CPU " + std::to_string(c) + " does not exist: this machine has CPUs " +
             (count == 1 ? std::string("0") : "0-" + std::to_string(count - 1));
  return "";
}

RealtimeReport setUpRealtime(const RealtimeOptions& o) {
  if (const std::string invalid = checkRealtimeOptions(o); !invalid.empty())
    throw std::invalid_argument(invalid);
  RealtimeReport report;
  // Each step: run it if asked for; done when it returns no warning.
  const auto step = [&report](bool asked, bool& done, auto&& run) {
    if (!asked) return;
    std::string warning = run();
    done = warning.empty();
    if (!done) report.warnings.push_back(std::move(warning));
  };
  step(o.lock_memory, report.memory_locked, [] { return lockMemory(); });
  step(o.prefault_heap_kib > 0, report.heap_prefaulted,
       [&] { return prefaultHeap(o.prefault_heap_kib); });
  step(o.prefault_stack_kib > 0, report.stack_prefaulted,
       [&] { return prefaultStack(o.prefault_stack_kib); });
  step(!o.cpus.empty(), report.affinity, [&] { return pinToCpus(o.cpus); });
  step(o.fifo_priority != 0, report.fifo, [&] { return runFifo(o.fifo_priority); });
  return report;
}

}  // namespace walker::hal
