#include "committed_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <utility>

namespace walker::app {

CommittedFile::CommittedFile(std::string path, ErrorReport report)
    : path_(std::move(path)), report_(std::move(report)) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw std::runtime_error(path_ + ": cannot create telemetry file: " + std::strerror(errno));
  struct stat st {};
  regular_ = fstat(fd_, &st) == 0 && S_ISREG(st.st_mode);
}

CommittedFile::~CommittedFile() {
  if (fd_ >= 0) ::close(fd_);
}

bool CommittedFile::append(const void* data, std::size_t size) noexcept {
  if (failed_ || fd_ < 0) return false;
  const auto* p = static_cast<const char*>(data);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd_, p + done, size - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    const int error = n < 0 ? errno : ENOSPC;  // a regular file writes 0 bytes only when full
    std::string what = "write failed after " + std::to_string(committed_) + " bytes";
    // Cut the torn unit off, so the file ends after the last complete one.
    if (done > 0 && regular_ && ftruncate(fd_, static_cast<off_t>(committed_)) != 0)
      what += " (and the partial write could not be cut off: " + std::string(std::strerror(errno)) +
              ")";
    fail(what, error);
    return false;
  }
  committed_ += size;
  return true;
}

bool CommittedFile::sync() noexcept {
  if (failed_ || fd_ < 0) return false;
  if (regular_ && fdatasync(fd_) != 0) {
    fail("fdatasync failed", errno);
    return false;
  }
  return true;
}

bool CommittedFile::close() noexcept {
  if (fd_ < 0) return !failed_;
  // Special files (/dev/null, /dev/full, pipes) cannot be synchronised: not a failure.
  if (fsync(fd_) != 0 && errno != EINVAL && errno != EROFS && !failed_) fail("fsync failed", errno);
  if (::close(fd_) != 0 && !failed_) fail("close failed", errno);
  fd_ = -1;
  return !failed_;
}

void CommittedFile::fail(const std::string& what, int error) noexcept {
  failed_ = true;
  try {
    error_ = path_ + ": telemetry " + what + ": " + std::strerror(error) +
             "; writing stopped, what is in the file stays readable";
    if (report_) {
      report_(error_);
    } else {
      spdlog::error("{}", error_);
    }
  } catch (...) {  // reporting must not take the writer down with it
  }
}

}  // namespace walker::app
