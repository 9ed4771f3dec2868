#include "other_user.hpp"

#include <sys/stat.h>

#include <filesystem>
#include <system_error>

namespace walker::test {

namespace fs = std::filesystem;

namespace {

/// Whether every folder above `path` lets uid:gid through (others' x, its group's x, or owned).
bool reachableBy(const fs::path& path, uid_t uid, gid_t gid) {
  for (fs::path d = fs::absolute(path).parent_path();; d = d.parent_path()) {
    struct stat st {};
    if (::stat(d.c_str(), &st) != 0) return false;
    const bool through = (st.st_mode & S_IXOTH) != 0 || st.st_uid == uid ||
                         (st.st_gid == gid && (st.st_mode & S_IXGRP) != 0);
    if (!through) return false;
    if (d == d.root_path()) return true;
  }
}

}  // namespace

ReachableCopy::ReachableCopy(const std::string& file) {
  const fs::path copy = folder_.path() / fs::path(file).filename();
  std::error_code ec;
  fs::copy_file(file, copy, ec);
  if (ec) {
    error_ = "cannot copy " + file + ": " + ec.message();
    return;
  }
  if (::chmod(folder_.path().c_str(), 0755) != 0 || ::chmod(copy.c_str(), 0755) != 0) {
    error_ = "cannot open " + folder_.path().string() + " to other users";
    return;
  }
  if (!reachableBy(copy, 65534, 65534)) {
    error_ =
        "the temporary folder " + folder_.path().string() + " is closed to other users (TMPDIR)";
    return;
  }
  path_ = copy.string();
}

}  // namespace walker::test
