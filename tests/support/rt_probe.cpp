#include "rt_probe.hpp"

#include <dlfcn.h>
#include <linux/audit.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <pthread.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <ucontext.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstddef>
#include <cstring>

namespace {

// The thread that counts is the one whose filter traps: the handler runs on it, so thread-local
// state is its own.
thread_local bool t_counting = false;
thread_local walker::test::RtProbeCounts t_counts;

[[maybe_unused]] void onSigsys(int, siginfo_t* info, void* context) {
  if (t_counting) {
    if (t_counts.syscalls < t_counts.first.size())
      t_counts.first[t_counts.syscalls] = info->si_syscall;
    ++t_counts.syscalls;
  }
#if defined(__x86_64__)
  // The call did not run; it returns -ENOSYS to its caller.
  static_cast<ucontext_t*>(context)->uc_mcontext.gregs[REG_RAX] = -ENOSYS;
#else
  (void)context;
#endif
}

}  // namespace

namespace walker::test {

std::string trapSystemCalls() {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  // Their runtimes make system calls of their own on the thread (its exit, their bookkeeping),
  // which the trap would fail: the probe runs in the normal build.
  return "not in a sanitizer build";
#elif !defined(__x86_64__)
  return "the system-call trap is written for x86-64";
#else
  struct sigaction sa {};
  sa.sa_sigaction = onSigsys;
  sa.sa_flags = SA_SIGINFO;
  sigemptyset(&sa.sa_mask);
  if (sigaction(SIGSYS, &sa, nullptr) != 0) return std::string("sigaction: ") + strerror(errno);
  // Not for another architecture's calls (allowed: this filter is a probe, not a sandbox).
  const unsigned allow_count = 4;
  sock_filter filter[] = {
      BPF_STMT(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, arch)),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, AUDIT_ARCH_X86_64, 1, 0),
      BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW),
      BPF_STMT(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, nr)),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, __NR_clock_gettime, allow_count, 0),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, __NR_rt_sigreturn, allow_count - 1, 0),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, __NR_exit, allow_count - 2, 0),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, __NR_exit_group, allow_count - 3, 0),
      BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_TRAP),
      BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW),
  };
  sock_fprog prog{static_cast<unsigned short>(sizeof filter / sizeof filter[0]), filter};
  if (prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0)
    return std::string("PR_SET_NO_NEW_PRIVS: ") + strerror(errno);
  // Without SECCOMP_FILTER_FLAG_TSYNC: this thread only.
  if (syscall(__NR_seccomp, SECCOMP_SET_MODE_FILTER, 0, &prog) != 0)
    return std::string("seccomp: ") + strerror(errno);
  return "";
#endif
}

void beginRtProbe() noexcept {
  t_counts = RtProbeCounts{};
  t_counting = true;
}

RtProbeCounts endRtProbe() noexcept {
  t_counting = false;
  return t_counts;
}

}  // namespace walker::test

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
namespace walker::test {
bool locksCounted() noexcept {
  return false;
}
}  // namespace walker::test
#else
namespace walker::test {
bool locksCounted() noexcept {
  return true;
}
}  // namespace walker::test

namespace {
inline void noteLock() noexcept {
  if (t_counting) ++t_counts.locks;
}

// Counts, then calls glibc's own implementation (the next definition after this one, looked up on
// first use).
template <typename Lock>
int countedLock(int (*&real)(Lock*), const char* name, Lock* lock) noexcept {
  noteLock();
  if (real == nullptr) real = reinterpret_cast<int (*)(Lock*)>(dlsym(RTLD_NEXT, name));
  return real(lock);
}

int (*g_mutex_lock)(pthread_mutex_t*), (*g_mutex_trylock)(pthread_mutex_t*);
int (*g_rdlock)(pthread_rwlock_t*), (*g_wrlock)(pthread_rwlock_t*);
int (*g_tryrdlock)(pthread_rwlock_t*), (*g_trywrlock)(pthread_rwlock_t*);
}  // namespace

extern "C" {
int pthread_mutex_lock(pthread_mutex_t* m) {
  return countedLock(g_mutex_lock, "pthread_mutex_lock", m);
}
int pthread_mutex_trylock(pthread_mutex_t* m) {
  return countedLock(g_mutex_trylock, "pthread_mutex_trylock", m);
}
int pthread_rwlock_rdlock(pthread_rwlock_t* l) {
  return countedLock(g_rdlock, "pthread_rwlock_rdlock", l);
}
int pthread_rwlock_wrlock(pthread_rwlock_t* l) {
  return countedLock(g_wrlock, "pthread_rwlock_wrlock", l);
}
int pthread_rwlock_tryrdlock(pthread_rwlock_t* l) {
  return countedLock(g_tryrdlock, "pthread_rwlock_tryrdlock", l);
}
int pthread_rwlock_trywrlock(pthread_rwlock_t* l) {
  return countedLock(g_trywrlock, "pthread_rwlock_trywrlock", l);
}
}
#endif
