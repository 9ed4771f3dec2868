#include "walker/hal/instance_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <utility>

#include "walker/hal/io_result.hpp"
#include "walker/hal/process_info.hpp"

namespace walker::hal {

namespace {

/// "walkerd (pid 1234)" from the pid the holder wrote, or a plainer phrase when it is unknown.
std::string describeHolder(int fd, const std::string& lock_path) {
  char text[32] = {};
  const ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
  long pid = 0;
  if (n > 0) {
    const auto parsed = std::from_chars(text, text + n, pid);
    if (parsed.ec != std::errc() || pid <= 0) pid = 0;
  }
  // The holder writes its pid right after locking: an empty file is a holder in that instant.
  if (pid == 0) return "another process (lock file " + lock_path + ")";
  const std::string name = processName(static_cast<pid_t>(pid));
  return (name.empty() ? std::string("another process") : name) + " (pid " + std::to_string(pid) +
         ")";
}

/// Records the holder: "1234\n". The lock holds even if this fails (a full /run); only the
/// holder's name in another instance's message is lost then.
void writeHolder(int fd) noexcept {
  char text[24];
  auto res = std::to_chars(text, text + sizeof text - 1, static_cast<long>(::getpid()));
  *res.ptr++ = '\n';
  if (::ftruncate(fd, 0) == 0) {
    [[maybe_unused]] const ssize_t n =
        ::pwrite(fd, text, static_cast<std::size_t>(res.ptr - text), 0);
  }
}

std::string resolvedDevicePath(const std::string& resource) {
  if (resource.empty() || resource.front() != '/') return resource;
  char resolved[PATH_MAX];
  return ::realpath(resource.c_str(), resolved) != nullptr ? std::string(resolved) : resource;
}

}  // namespace

std::string InstanceLock::lockFileName(const std::string& resource) {
  std::string name = resolvedDevicePath(resource);
  if (name.rfind("/dev/", 0) == 0) name.erase(0, 5);
  while (!name.empty() && name.front() == '/')
    name.erase(0, 1);
  for (char& c : name) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                       c == '.' || c == '_' || c == '-';
    if (c == '/' || c == ':' || c == ' ') {
      c = '-';
    } else if (!plain) {
      c = '_';
    }
  }
  return "walkerd-" + name + ".lock";
}

InstanceLock::Result InstanceLock::acquire(const std::string& lock_dir,
                                           const std::string& resource) {
  if (resource.empty()) return {std::nullopt, "instance lock: empty resource name"};
  return acquireFile(lock_dir + "/" + lockFileName(resource), resource);
}

InstanceLock::Result InstanceLock::acquireFile(const std::string& lock_path,
                                               const std::string& resource) {
  // O_NOFOLLOW: lock directories such as /run/lock are writable by everybody, and a planted
  // symbolic link must not make a root daemon truncate the file it points to.
  const int fd =
      ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_NOCTTY | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int e = errno;
    return {std::nullopt,
            "cannot lock " + resource + ": " +
                (e == ELOOP ? lock_path + " is a symbolic link" : describeErrno(lock_path, e))};
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return {std::nullopt, "cannot lock " + resource + ": " + lock_path + " is not a regular file"};
  }
  int rc = 0;
  do {
    rc = ::flock(fd, LOCK_EX | LOCK_NB);
  } while (rc != 0 && errno == EINTR);
  if (rc != 0) {
    const int e = errno;
    std::string error = e == EWOULDBLOCK
                            ? resource + " is held by " + describeHolder(fd, lock_path)
                            : "cannot lock " + resource + ": " + describeErrno(lock_path, e);
    ::close(fd);
    return {std::nullopt, std::move(error)};
  }
  writeHolder(fd);
  return {InstanceLock(fd, lock_path, resource), {}};
}

InstanceLock::InstanceLock(int fd, const std::string& path, const std::string& resource)
    : fd_(fd), path_(path), resource_(resource) {}

InstanceLock::InstanceLock(InstanceLock&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      path_(std::move(other.path_)),
      resource_(std::move(other.resource_)) {}

InstanceLock& InstanceLock::operator=(InstanceLock&& other) noexcept {
  if (this != &other) {
    release();
    fd_ = std::exchange(other.fd_, -1);
    path_ = std::move(other.path_);
    resource_ = std::move(other.resource_);
  }
  return *this;
}

InstanceLock::~InstanceLock() {
  release();
}

void InstanceLock::release() noexcept {
  // Closing the (only) descriptor of the open file description drops the flock.
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

}  // namespace walker::hal
