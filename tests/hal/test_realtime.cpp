// hal::setUpRealtime: as root every step takes effect (SCHED_FIFO seen by the scheduler, locked
// memory in /proc/self/status, the affinity mask, no page faults left for the pre-faulted stack
// and heap); without the privileges each step degrades with exactly one warning; invalid
// options are refused by name. Every set-up runs in a forked child, so the test process itself
// is never locked, pinned or made real-time.
#include "walker/hal/realtime.hpp"

#include <alloca.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace walker::hal {
namespace {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
// The sanitizers reserve terabytes of shadow memory (mlockall() would try to lock it, an
// address-space limit cannot be set below it) and bring their own allocator.
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif

/// Runs `body` in a forked child; returns what it printed as key=value lines.
std::multimap<std::string, std::string> inChild(const std::function<std::string()>& body) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    std::string out;
    try {
      out = body();
    } catch (const std::exception& e) {
      out = std::string("exception=") + e.what() + "\n";
    }
    std::size_t done = 0;
    while (done < out.size()) {
      const ssize_t n = write(fds[1], out.data() + done, out.size() - done);
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    _exit(0);
  }
  close(fds[1]);
  std::string text;
  char buf[4096];
  ssize_t n = 0;
  while ((n = read(fds[0], buf, sizeof buf)) > 0)
    text.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  std::multimap<std::string, std::string> kv;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    const auto eq = line.find('=');
    if (eq != std::string::npos) kv.emplace(line.substr(0, eq), line.substr(eq + 1));
  }
  kv.emplace("exit_status", std::to_string(status));
  return kv;
}

std::string get(const std::multimap<std::string, std::string>& kv, const std::string& key) {
  const auto it = kv.find(key);
  return it == kv.end() ? "<missing " + key + ">" : it->second;
}

std::string describe(const RealtimeReport& r) {
  std::string out = "memory_locked=" + std::to_string(r.memory_locked) + "\n" +
                    "stack_prefaulted=" + std::to_string(r.stack_prefaulted) + "\n" +
                    "heap_prefaulted=" + std::to_string(r.heap_prefaulted) + "\n" +
                    "fifo=" + std::to_string(r.fifo) + "\n" +
                    "affinity=" + std::to_string(r.affinity) + "\n";
  for (const auto& w : r.warnings)
    out += "warning=" + w + "\n";
  return out;
}

long statusKib(const std::string& field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(field + ":", 0) == 0) return std::atol(line.c_str() + field.size() + 1);
  return -1;
}

std::string cpuMask() {
  cpu_set_t set;
  CPU_ZERO(&set);
  pthread_getaffinity_np(pthread_self(), sizeof set, &set);
  std::string out;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &set)) {
      if (!out.empty()) out += ',';
      out += std::to_string(c);
    }
  return out;
}

long minorFaults() {
  rusage u{};
  getrusage(RUSAGE_THREAD, &u);
  return u.ru_minflt;
}

/// Writes one byte per page of `bytes` of stack below the caller, as the loop's deepest call
/// would.
[[gnu::noinline]] void useStack(std::size_t bytes) {
  auto* area = static_cast<volatile unsigned char*>(alloca(bytes));
  for (std::size_t offset = 4096; offset <= bytes; offset += 4096)
    area[bytes - offset] = 1;
}

/// Allocates, writes and frees `bytes`, as a non-real-time thread's buffer would.
[[gnu::noinline]] void useHeap(std::size_t bytes) {
  auto* block = static_cast<volatile unsigned char*>(std::malloc(bytes));
  for (std::size_t i = 0; i < bytes; i += 4096)
    block[i] = 1;
  std::free(const_cast<unsigned char*>(block));
}

/// Minor page faults of using 256 KiB of stack and then 2 MiB of heap (after a warm-up that
/// faults in the code and the small allocations involved).
std::string faultsOfLaterUse() {
  useStack(4096);
  useHeap(4096);
  long f0 = minorFaults();
  useStack(256 * 1024);
  const long stack_faults = minorFaults() - f0;
  f0 = minorFaults();
  useHeap(2 * 1024 * 1024);
  const long heap_faults = minorFaults() - f0;
  return "stack_faults=" + std::to_string(stack_faults) +
         "\nheap_faults=" + std::to_string(heap_faults) + "\n";
}

TEST(Realtime, InvalidOptionsAreRefusedByName) {
  const int count = configuredCpuCount();
  RealtimeOptions o;
  o.cpus = {0, count};
  EXPECT_EQ(checkRealtimeOptions(o), "cpus: CPU " + std::to_string(count) +
                                         " does not exist: this machine has CPUs " +
                                         (count == 1 ? "0" : "0-" + std::to_string(count - 1)));
  EXPECT_THROW(setUpRealtime(o), std::invalid_argument);
  o.cpus = {-1};
  EXPECT_NE(checkRealtimeOptions(o).find("CPU -1 does not exist"), std::string::npos);
  o.cpus = {};
  o.fifo_priority = 100;
  EXPECT_EQ(checkRealtimeOptions(o),
            "fifo_priority: 100 is outside 1..99 (0 keeps the normal "
            "scheduler)");
  o.fifo_priority = 0;
  EXPECT_EQ(checkRealtimeOptions(o), "");
}

TEST(Realtime, StepsNotAskedForAreLeftAloneWithoutAWarning) {
  const auto kv = inChild([] {
    RealtimeOptions o;
    o.lock_memory = false;
    o.prefault_stack_kib = 0;
    o.prefault_heap_kib = 0;
    o.fifo_priority = 0;
    const std::string mask = cpuMask();
    const RealtimeReport r = setUpRealtime(o);
    return describe(r) + "policy=" + std::to_string(sched_getscheduler(0)) +
           "\nmask_unchanged=" + std::to_string(mask == cpuMask()) +
           "\nlocked_kib=" + std::to_string(statusKib("VmLck")) + "\n";
  });
  EXPECT_EQ(kv.count("warning"), 0u);
  EXPECT_EQ(get(kv, "exception"), "<missing exception>");
  for (const char* step :
       {"memory_locked", "stack_prefaulted", "heap_prefaulted", "fifo", "affinity"})
    EXPECT_EQ(get(kv, step), "0") << step;
  EXPECT_EQ(get(kv, "policy"), std::to_string(SCHED_OTHER));
  EXPECT_EQ(get(kv, "mask_unchanged"), "1");
  EXPECT_EQ(get(kv, "locked_kib"), "0");
}

TEST(Realtime, PrefaultedStackAndHeapTakeNoPageFaultWhenUsedLater) {
  if (kSanitized)
    GTEST_SKIP() << "the sanitizer's allocator replaces glibc's: mallopt() is refused (and the "
                    "step says so), and its shadow memory faults pages of its own";
  // Baseline in one child: the same use faults every page in (this is what the loop is spared).
  const auto before = inChild([] { return faultsOfLaterUse(); });
  const auto after = inChild([] {
    RealtimeOptions o;
    o.lock_memory = false;
    o.fifo_priority = 0;
    o.prefault_stack_kib = 512;
    o.prefault_heap_kib = 4096;
    const RealtimeReport r = setUpRealtime(o);
    return describe(r) + faultsOfLaterUse();
  });
  RecordProperty("faults_without_prefault",
                 get(before, "stack_faults") + " stack, " + get(before, "heap_faults") + " heap");
  RecordProperty("faults_after_prefault",
                 get(after, "stack_faults") + " stack, " + get(after, "heap_faults") + " heap");
  EXPECT_EQ(get(after, "stack_prefaulted"), "1");
  EXPECT_EQ(get(after, "heap_prefaulted"), "1");
  EXPECT_EQ(after.count("warning"), 0u) << get(after, "warning");
  // 64 pages of stack, 512 of heap: without pre-faulting (nearly) each one faults.
  EXPECT_GE(std::atol(get(before, "stack_faults").c_str()), 32);
  EXPECT_GE(std::atol(get(before, "heap_faults").c_str()), 256);
  EXPECT_LE(std::atol(get(after, "stack_faults").c_str()), 4);
  EXPECT_LE(std::atol(get(after, "heap_faults").c_str()), 4);
}

TEST(Realtime, AsRootMemoryIsLockedAndTheThreadRunsFifoOnTheChosenCpu) {
  if (kSanitized) GTEST_SKIP() << "mlockall() under a sanitizer would lock its shadow memory";
  // Precondition, with the raw calls: does this machine permit them at all?
  const auto probe = inChild([] {
    sched_param p{};
    p.sched_priority = 10;
    return "lock=" + std::to_string(mlockall(MCL_CURRENT) == 0) +
           "\nfifo=" + std::to_string(sched_setscheduler(0, SCHED_FIFO, &p) == 0) + "\n";
  });
  if (get(probe, "lock") != "1" || get(probe, "fifo") != "1")
    GTEST_SKIP() << "this machine does not permit mlockall / SCHED_FIFO (not root or no "
                    "CAP_IPC_LOCK / CAP_SYS_NICE)";
  const int cpu = configuredCpuCount() - 1;
  const auto kv = inChild([cpu] {
    RealtimeOptions o;
    o.prefault_stack_kib = 256;
    o.prefault_heap_kib = 2048;
    o.fifo_priority = 10;  // low: this is a shared build machine
    o.cpus = {cpu};
    const RealtimeReport r = setUpRealtime(o);
    int policy = -1;
    sched_param param{};
    pthread_getschedparam(pthread_self(), &policy, &param);
    return describe(r) + "policy=" + std::to_string(policy) +
           "\npriority=" + std::to_string(param.sched_priority) +
           "\nkernel_policy=" + std::to_string(sched_getscheduler(0)) + "\nmask=" + cpuMask() +
           "\nlocked_kib=" + std::to_string(statusKib("VmLck")) + "\n";
  });
  EXPECT_EQ(kv.count("warning"), 0u) << get(kv, "warning");
  for (const char* step :
       {"memory_locked", "stack_prefaulted", "heap_prefaulted", "fifo", "affinity"})
    EXPECT_EQ(get(kv, step), "1") << step;
  EXPECT_EQ(get(kv, "policy"), std::to_string(SCHED_FIFO));
  EXPECT_EQ(get(kv, "kernel_policy"), std::to_string(SCHED_FIFO));
  EXPECT_EQ(get(kv, "priority"), "10");
  EXPECT_EQ(get(kv, "mask"), std::to_string(cpu));
  // Everything resident is locked, the 2 MiB pre-faulted heap included.
  EXPECT_GE(std::atol(get(kv, "locked_kib").c_str()), 2048);
  RecordProperty("locked_kib", get(kv, "locked_kib"));
}

/// Runs `body` on a thread with a `stack_kib` stack and returns its result.
std::string onSmallStack(std::size_t stack_kib, const std::function<std::string()>& body) {
  struct Call {
    const std::function<std::string()>* body;
    std::string result;
  } call{&body, {}};
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setstacksize(&attr, stack_kib * 1024);
  pthread_t thread;
  const int error = pthread_create(
      &thread, &attr,
      [](void* arg) -> void* {
        auto* c = static_cast<Call*>(arg);
        c->result = (*c->body)();
        return nullptr;
      },
      &call);
  pthread_attr_destroy(&attr);
  if (error != 0) return "exception=pthread_create failed\n";
  pthread_join(thread, nullptr);
  return call.result;
}

TEST(Realtime, WithoutPrivilegesEachStepDegradesWithExactlyOneWarning) {
  if (kSanitized) GTEST_SKIP() << "an address-space limit cannot be set under a sanitizer";
  if (geteuid() != 0) GTEST_SKIP() << "dropping privileges needs a root test process";
  const auto kv = inChild([] {
    // Limits a non-root service gets by default, then no more root (which also clears the
    // effective capabilities, CAP_SYS_NICE and CAP_IPC_LOCK among them).
    const rlimit no_rtprio{0, 0};
    const rlimit memlock{64 * 1024, 64 * 1024};
    if (setrlimit(RLIMIT_RTPRIO, &no_rtprio) != 0 || setrlimit(RLIMIT_MEMLOCK, &memlock) != 0)
      return std::string("exception=setrlimit failed\n");
    if (seteuid(65534) != 0) return std::string("exception=seteuid(nobody) failed\n");
    // A thread with a 256 KiB stack asks for 512 KiB of it, and for more heap than its
    // address-space limit leaves.
    return onSmallStack(256, [] {
      const rlimit as{static_cast<rlim_t>(statusKib("VmSize") + 32 * 1024) * 1024, RLIM_INFINITY};
      if (setrlimit(RLIMIT_AS, &as) != 0) return std::string("exception=RLIMIT_AS failed\n");
      RealtimeOptions o;
      o.prefault_stack_kib = 512;
      o.prefault_heap_kib = 64 * 1024;
      o.fifo_priority = 80;
      return describe(setUpRealtime(o));
    });
  });
  EXPECT_EQ(get(kv, "exception"), "<missing exception>");
  for (const char* step : {"memory_locked", "stack_prefaulted", "heap_prefaulted", "fifo"})
    EXPECT_EQ(get(kv, step), "0") << step;
  std::vector<std::string> warnings;
  for (auto [it, end] = kv.equal_range("warning"); it != end; ++it)
    warnings.push_back(it->second);
  for (std::size_t i = 0; i < warnings.size(); ++i)
    RecordProperty("warning_" + std::to_string(i), warnings[i]);
  ASSERT_EQ(warnings.size(), 4u);
  // In step order, each naming the step, the reason and the limit that caused it.
  EXPECT_EQ(warnings[0].rfind("memory lock: mlockall(MCL_CURRENT|MCL_FUTURE) failed: ", 0), 0u)
      << warnings[0];
  EXPECT_NE(warnings[0].find("RLIMIT_MEMLOCK is 65536 bytes"), std::string::npos);
  EXPECT_EQ(warnings[1].rfind("heap pre-fault: could not allocate 65536 KiB", 0), 0u)
      << warnings[1];
  EXPECT_EQ(warnings[2].rfind("stack pre-fault: 512 KiB asked for but only ", 0), 0u)
      << warnings[2];
  EXPECT_EQ(warnings[3].rfind("SCHED_FIFO priority 80: Operation not permitted", 0), 0u)
      << warnings[3];
  EXPECT_NE(warnings[3].find("RLIMIT_RTPRIO is 0"), std::string::npos);
}

/// A cgroup-v1 cpuset holding only CPU 0, removed on destruction; empty path when this machine
/// has none to offer (no cpuset hierarchy, not writable, a single CPU).
class CpusetOfCpuZero {
 public:
  CpusetOfCpuZero() {
    const std::string root = "/sys/fs/cgroup/cpuset";
    std::ifstream mems_in(root + "/cpuset.mems");
    std::string mems;
    if (configuredCpuCount() < 2 || !std::getline(mems_in, mems)) return;
    const std::string dir = root + "/walker_test_realtime_" + std::to_string(getpid());
    if (mkdir(dir.c_str(), 0755) != 0) return;
    path_ = dir;
    std::ofstream(dir + "/cpuset.cpus") << "0\n";
    std::ofstream(dir + "/cpuset.mems") << mems << "\n";
  }
  ~CpusetOfCpuZero() {
    if (!path_.empty()) rmdir(path_.c_str());
  }
  CpusetOfCpuZero(const CpusetOfCpuZero&) = delete;
  CpusetOfCpuZero& operator=(const CpusetOfCpuZero&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

TEST(Realtime, ACpusetThatExcludesTheCpusDegradesAffinityWithOneWarning) {
  const CpusetOfCpuZero cpuset;
  if (cpuset.path().empty())
    GTEST_SKIP() << "no writable cgroup-v1 cpuset with two CPUs here to confine a child in";
  const std::string procs = cpuset.path() + "/cgroup.procs";
  const auto kv = inChild([&procs] {
    std::ofstream(procs) << getpid() << "\n";
    if (cpuMask() != "0") return std::string("exception=not confined to CPU 0\n");
    RealtimeOptions o;
    o.lock_memory = false;
    o.prefault_stack_kib = 0;
    o.prefault_heap_kib = 0;
    o.fifo_priority = 0;
    o.cpus = {1};
    std::string out = describe(setUpRealtime(o));
    o.cpus = {0, 1};  // half of it allowed: pinned to the half, and said so
    const RealtimeReport partial = setUpRealtime(o);
    out += "partial_affinity=" + std::to_string(partial.affinity) + "\n";
    for (const auto& w : partial.warnings)
      out += "partial_warning=" + w + "\n";
    return out + "mask=" + cpuMask() + "\n";
  });
  EXPECT_EQ(get(kv, "exception"), "<missing exception>");
  EXPECT_EQ(get(kv, "affinity"), "0");
  ASSERT_EQ(kv.count("warning"), 1u);
  EXPECT_EQ(get(kv, "warning")
                .rfind("CPU affinity 1: Invalid argument (this thread may run on "
                       "CPUs 0;",
                       0),
            0u)
      << get(kv, "warning");
  EXPECT_EQ(get(kv, "partial_affinity"), "0");
  ASSERT_EQ(kv.count("partial_warning"), 1u);
  EXPECT_EQ(get(kv, "partial_warning"),
            "CPU affinity 0-1: only CPUs 0 granted (a cpuset or the unit's CPUAffinity= "
            "excludes the others)");
  EXPECT_EQ(get(kv, "mask"), "0");
}

}  // namespace
}  // namespace walker::hal
