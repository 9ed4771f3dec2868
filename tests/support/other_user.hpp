#pragma once
// What a test child that dropped to another user (nobody, a service user) must exec, placed where
// that user can reach it from any checkout location (issue 24). A checkout under a folder only
// its owner may enter (/root, a Debian 12 home, `mktemp -d`) closes the build tree to every other
// user: root still runs the test, but the child it forks as uid 65534 cannot exec a binary there.
#include <sys/types.h>

#include <string>

namespace walker::test {

/// Whether every folder above `path` lets uid:gid through (others' x, its group's x, or owned).
bool reachableBy(const std::string& path, uid_t uid, gid_t gid);

/// A copy of the executable `file` in a new world-searchable (0755) folder under the system's
/// temporary folder, removed with the object. `path()` is empty and `error()` says why when the
/// copy failed or the temporary folder itself is closed to others (TMPDIR in a private folder).
class ReachableCopy {
 public:
  explicit ReachableCopy(const std::string& file);
  ~ReachableCopy();
  ReachableCopy(const ReachableCopy&) = delete;
  ReachableCopy& operator=(const ReachableCopy&) = delete;

  const std::string& path() const noexcept { return path_; }
  const std::string& error() const noexcept { return error_; }

 private:
  std::string folder_;
  std::string path_;
  std::string error_;
};

}  // namespace walker::test
