#pragma once
// What a test child that dropped to another user (nobody, a service user) must exec, placed where
// that user can reach it from any checkout location (issue 24). A checkout under a folder only
// its owner may enter (/root, a Debian 12 home, `mktemp -d`) closes the build tree to every other
// user: root still runs the test, but the child it forks as uid 65534 cannot exec a binary there.
#include <string>

#include "temp_folder.hpp"

namespace walker::test {

/// A copy of the executable `file` in the test's own TempFolder, opened to others (0755) and
/// removed with the object. `path()` is empty and `error()` says why when the copy failed or the
/// temporary folder itself is closed to uid 65534 (TMPDIR in a private folder).
class ReachableCopy {
 public:
  explicit ReachableCopy(const std::string& file);

  const std::string& path() const noexcept { return path_; }
  const std::string& error() const noexcept { return error_; }

 private:
  TempFolder folder_{"reachable"};
  std::string path_;
  std::string error_;
};

}  // namespace walker::test
