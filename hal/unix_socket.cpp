#include "walker/hal/unix_socket.hpp"

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace walker::hal {

namespace {

/// sockaddr_un for `path`; false when the path does not fit (108 bytes with its NUL).
bool toSockaddr(const std::string& path, sockaddr_un& address) noexcept {
  address = {};
  address.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof address.sun_path) return false;
  std::memcpy(address.sun_path, path.c_str(), path.size() + 1);
  return true;
}

std::string tooLong(const std::string& path) {
  return path + ": a Unix socket path must be 1 to " +
         std::to_string(sizeof(sockaddr_un::sun_path) - 1) + " bytes long";
}

IoResult fromErrno(int error) noexcept {
  if (error == EAGAIN || error == EWOULDBLOCK) return IoResult::wouldBlock();
  if (error == ECONNRESET || error == EPIPE || error == ENOTCONN) return IoResult::closed(error);
  return IoResult::failed(error);
}

}  // namespace

UnixStream::~UnixStream() {
  close();
}

UnixStream::UnixStream(UnixStream&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}

UnixStream& UnixStream::operator=(UnixStream&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

void UnixStream::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

IoResult UnixStream::read(std::span<std::uint8_t> into) noexcept {
  if (fd_ < 0) return IoResult::closed();
  for (;;) {
    const ssize_t n = ::recv(fd_, into.data(), into.size(), 0);
    if (n > 0) return IoResult::done(static_cast<std::size_t>(n));
    if (n == 0) return IoResult::closed();
    if (errno != EINTR) return fromErrno(errno);
  }
}

IoResult UnixStream::write(std::span<const std::uint8_t> bytes) noexcept {
  if (fd_ < 0) return IoResult::closed();
  for (;;) {
    const ssize_t n = ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    if (n >= 0) return IoResult::done(static_cast<std::size_t>(n));
    if (errno != EINTR) return fromErrno(errno);
  }
}

std::optional<PeerIdentity> UnixStream::peer(int& error) const {
  ucred cred{};
  socklen_t length = sizeof cred;
  if (::getsockopt(fd_, SOL_SOCKET, SO_PEERCRED, &cred, &length) != 0) {
    error = errno;
    return std::nullopt;
  }
  PeerIdentity id;
  id.pid = cred.pid;
  id.uid = cred.uid;
  id.gid = cred.gid;
  // SO_PEERGROUPS answers ERANGE with the size it needs when the buffer is too small.
  id.groups.resize(32);
  for (;;) {
    length = static_cast<socklen_t>(id.groups.size() * sizeof(gid_t));
    if (::getsockopt(fd_, SOL_SOCKET, SO_PEERGROUPS, id.groups.data(), &length) == 0) {
      id.groups.resize(length / sizeof(gid_t));
      return id;
    }
    if (errno == ERANGE && length / sizeof(gid_t) > id.groups.size()) {
      id.groups.resize(length / sizeof(gid_t));
      continue;
    }
    if (errno == ENOPROTOOPT) {  // kernel < 4.13: no supplementary groups known (fails closed)
      id.groups.clear();
      return id;
    }
    error = errno;
    return std::nullopt;
  }
}

UnixListener::~UnixListener() {
  close();
}

std::string UnixListener::listen(const std::string& path, unsigned mode, std::optional<gid_t> group,
                                 int backlog) {
  close();
  sockaddr_un address{};
  if (!toSockaddr(path, address)) return tooLong(path);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) return describeErrno("socket(AF_UNIX)", errno);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    const int e = errno;
    ::close(fd);
    return describeErrno(path, e);
  }
  // Bound but not listening: a connect() now is refused, so the file's mode and group are in
  // place before anybody can reach the server through it.
  struct stat st {};
  std::string error;
  if (::lstat(path.c_str(), &st) != 0 || !S_ISSOCK(st.st_mode)) {
    error = path + ": the socket file vanished or was replaced right after bind";
  } else if (::chmod(path.c_str(), static_cast<mode_t>(mode)) != 0) {
    error = describeErrno(path + ": chmod", errno);
  } else if (group && st.st_gid != *group &&
             ::lchown(path.c_str(), static_cast<uid_t>(-1), *group) != 0) {
    // Only when the file does not have the group already: it is made with our effective gid,
    // which under walkerd.service is the control group (walkerd), and the unit's system-call
    // filter refuses the @chown calls (issue 20: this lchown's EPERM ended walkerd's start).
    error = describeErrno("lchown(" + path + ", gid " + std::to_string(*group) + ")", errno);
  } else if (::listen(fd, backlog) != 0) {
    error = describeErrno(path + ": listen", errno);
  }
  if (!error.empty()) {
    ::close(fd);
    // Ours (just bound, same inode): remove it so that a retry finds a clean path.
    struct stat now {};
    if (::lstat(path.c_str(), &now) == 0 && now.st_dev == st.st_dev && now.st_ino == st.st_ino)
      ::unlink(path.c_str());
    return error;
  }
  fd_ = fd;
  path_ = path;
  device_ = st.st_dev;
  inode_ = st.st_ino;
  return {};
}

IoResult UnixListener::accept(UnixStream& out) noexcept {
  if (fd_ < 0) return IoResult::closed();
  for (;;) {
    const int fd = ::accept4(fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd >= 0) {
      out = UnixStream(fd);
      return IoResult::done(0);
    }
    // A connection that was reset while queued is the client's problem, not the listener's.
    if (errno == EINTR || errno == ECONNABORTED) continue;
    return errno == EAGAIN || errno == EWOULDBLOCK ? IoResult::wouldBlock()
                                                   : IoResult::failed(errno);
  }
}

void UnixListener::close() noexcept {
  if (fd_ < 0) return;
  ::close(fd_);
  fd_ = -1;
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0 && S_ISSOCK(st.st_mode) && st.st_dev == device_ &&
      st.st_ino == inode_)
    ::unlink(path_.c_str());
}

int connectUnix(const std::string& path, int timeout_ms, UnixStream& out) noexcept {
  sockaddr_un address{};
  if (!toSockaddr(path, address)) return ENAMETOOLONG;
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return errno;
  UnixStream stream(fd);
  // A blocking AF_UNIX connect waits (up to SO_SNDTIMEO) only while the backlog is full; it
  // never waits for a peer that does not exist.
  timeval timeout{};
  timeout.tv_sec = timeout_ms / 1000;
  timeout.tv_usec = static_cast<suseconds_t>(timeout_ms % 1000) * 1000;
  if (::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout) != 0) return errno;
  int rc = 0;
  do {
    rc = ::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address);
  } while (rc != 0 && errno == EINTR);
  if (rc != 0) return errno;
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) != 0) return errno;
  out = std::move(stream);
  return 0;
}

std::string removeStaleSocket(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0)
    return errno == ENOENT ? std::string() : describeErrno(path, errno);
  if (!S_ISSOCK(st.st_mode)) return path + ": exists and is not a socket; not removing it";
  if (::unlink(path.c_str()) != 0 && errno != ENOENT)
    return describeErrno(path + ": cannot remove the stale socket", errno);
  return {};
}

}  // namespace walker::hal
