#pragma once
// A child process for tests that talk to peers nobody here wrote (python-can, socat, tools/):
// spawned with posix_spawnp, waited for with a timeout, terminated by its pid on destruction.
#include <sys/types.h>

#include <string>
#include <vector>

namespace walker::test {

class ChildProcess {
 public:
  /// Starts argv[0] (looked up on PATH) with the given arguments; its output goes to ours.
  explicit ChildProcess(const std::vector<std::string>& argv);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool started() const noexcept { return pid_ > 0; }
  /// Waits up to `seconds`; the exit status, or −1 on timeout / abnormal end.
  int wait(double seconds);
  void terminate() noexcept;

 private:
  pid_t pid_ = -1;
};

/// True when `program` is found on PATH and executable.
bool onPath(const std::string& program);
/// True when /usr/bin/python3 can import every module of `modules` (comma-separated).
bool pythonHas(const std::string& modules);
/// A new empty directory under the test temp dir.
std::string makeTempDir(const std::string& prefix);
/// Waits up to `seconds` for `path` to exist.
bool waitForPath(const std::string& path, double seconds);

}  // namespace walker::test
