#include "other_user.hpp"

#include <sys/stat.h>

#include <filesystem>
#include <system_error>

#include "child_process.hpp"

namespace walker::test {

namespace fs = std::filesystem;

bool reachableBy(const std::string& path, uid_t uid, gid_t gid) {
  for (fs::path d = fs::absolute(path).parent_path();; d = d.parent_path()) {
    struct stat st {};
    if (::stat(d.c_str(), &st) != 0) return false;
    const bool through = (st.st_mode & S_IXOTH) != 0 || st.st_uid == uid ||
                         (st.st_gid == gid && (st.st_mode & S_IXGRP) != 0);
    if (!through) return false;
    if (d == d.root_path()) return true;
  }
}

ReachableCopy::ReachableCopy(const std::string& file) {
  folder_ = makeTempDir("reachable");
  if (folder_.empty()) {
    error_ = "cannot make a temporary folder";
    return;
  }
  const std::string copy = folder_ + "/" + fs::path(file).filename().string();
  std::error_code ec;
  fs::copy_file(file, copy, ec);
  if (ec) {
    error_ = "cannot copy " + file + ": " + ec.message();
    return;
  }
  if (::chmod(folder_.c_str(), 0755) != 0 || ::chmod(copy.c_str(), 0755) != 0) {
    error_ = "cannot open " + folder_ + " to other users";
    return;
  }
  if (!reachableBy(copy, 65534, 65534)) {
    error_ = "the temporary folder " + folder_ + " is closed to other users (TMPDIR)";
    return;
  }
  path_ = copy;
}

ReachableCopy::~ReachableCopy() {
  std::error_code ignored;
  if (!folder_.empty()) fs::remove_all(folder_, ignored);
}

}  // namespace walker::test
