// refuse_syscalls CALL[,CALL...] -- PROGRAM [ARG...]: runs PROGRAM under a seccomp filter that
// answers the named system calls with EPERM and allows every other one — what walkerd.service's
// SystemCallFilter= with SystemCallErrorNumber=EPERM does to a call it does not list. The CLI
// tests use it to show that a refused call ends walkerd with a message naming the call, never in
// std::terminate (issue 20). x86-64 only, as the machine is; another architecture's calls pass.
#include <linux/audit.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Call {
  const char* name;
  int nr;
};

// The calls the tests refuse (add one here to refuse it).
constexpr Call kCalls[] = {
    {"listen", __NR_listen},
    {"bind", __NR_bind},
    {"lchown", __NR_lchown},
    {"fchown", __NR_fchown},
    {"fchownat", __NR_fchownat},
    {"clone3", __NR_clone3},
    {"mlockall", __NR_mlockall},
    {"sched_setscheduler", __NR_sched_setscheduler},
    {"inotify_init1", __NR_inotify_init1},
};

int numberOf(const std::string& name) {
  for (const Call& c : kCalls)
    if (name == c.name) return c.nr;
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4 || std::strcmp(argv[2], "--") != 0) {
    std::fprintf(stderr, "usage: refuse_syscalls CALL[,CALL...] -- PROGRAM [ARG...]\n");
    return 2;
  }
  std::vector<int> refused;
  std::stringstream names(argv[1]);
  for (std::string name; std::getline(names, name, ',');) {
    const int nr = numberOf(name);
    if (nr < 0) {
      std::fprintf(stderr, "refuse_syscalls: unknown call \"%s\"\n", name.c_str());
      return 2;
    }
    refused.push_back(nr);
  }
  // arch != x86-64: allow; nr in the list: EPERM; anything else: allow.
  std::vector<sock_filter> program = {
      BPF_STMT(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, arch)),
      BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, AUDIT_ARCH_X86_64, 1, 0),
      BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW),
      BPF_STMT(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, nr)),
  };
  for (std::size_t i = 0; i < refused.size(); ++i) {
    // Jump over the remaining comparisons and the ALLOW to the EPERM at the end.
    const auto skip = static_cast<unsigned char>(refused.size() - i);
    program.push_back(
        BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, static_cast<unsigned>(refused[i]), skip, 0));
  }
  program.push_back(BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW));
  program.push_back(BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ERRNO | (EPERM & SECCOMP_RET_DATA)));
  const sock_fprog prog{static_cast<unsigned short>(program.size()), program.data()};
  if (::prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0 ||
      ::syscall(__NR_seccomp, SECCOMP_SET_MODE_FILTER, 0, &prog) != 0) {
    std::fprintf(stderr, "refuse_syscalls: seccomp: %s\n", std::strerror(errno));
    return 1;
  }
  ::execvp(argv[3], argv + 3);
  std::fprintf(stderr, "refuse_syscalls: %s: %s\n", argv[3], std::strerror(errno));
  return 127;
}
