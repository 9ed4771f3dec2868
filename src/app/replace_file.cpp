#include "walker/app/replace_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace walker::app {

namespace {

std::string directoryOf(const std::string& file) {
  const auto slash = file.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : file.substr(0, slash);
}

ReplaceFileError failure(const std::string& file, const char* step) {
  return {file, step, errno};
}

/// Writes, sets the mode, syncs and closes `fd` (always closed).
std::optional<ReplaceFileError> fill(int fd, const std::string& tmp, std::string_view bytes,
                                     const ReplaceFileOptions& o) {
  std::optional<ReplaceFileError> e;
  std::size_t done = 0;
  while (!e && done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      if (n == 0) errno = ENOSPC;  // a regular file takes 0 bytes only when it cannot grow
      e = failure(tmp, "write");
    } else {
      done += static_cast<std::size_t>(n);
    }
  }
  if (!e && o.mode && ::fchmod(fd, *o.mode) != 0) e = failure(tmp, "chmod");
  if (!e && o.durable && ::fsync(fd) != 0) e = failure(tmp, "fsync");
  const int saved = errno;
  if (::close(fd) != 0 && !e) e = failure(tmp, "close");
  errno = saved;
  return e;
}

}  // namespace

std::string ReplaceFileError::message() const {
  return file + ": " + step + ": " + std::strerror(error);
}

std::optional<ReplaceFileError> replaceFile(const std::string& file, std::string_view bytes,
                                            const ReplaceFileOptions& o) {
  const std::string tmp = file + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return failure(tmp, "create");
  std::optional<ReplaceFileError> e = fill(fd, tmp, bytes, o);
  if (!e && ::rename(tmp.c_str(), file.c_str()) != 0) e = failure(file, "rename");
  if (e) {
    ::unlink(tmp.c_str());  // FILE is untouched; the half-made copy goes
    return e;
  }
  if (!o.durable) return std::nullopt;
  // The rename is durable only once the folder's entry is on disk.
  const int dir = ::open(directoryOf(file).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir < 0) return failure(file, "open its directory");
  if (::fsync(dir) != 0) e = failure(file, "fsync its directory");
  ::close(dir);
  return e;
}

}  // namespace walker::app
