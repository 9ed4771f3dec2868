#pragma once
// Unix stream sockets for the control socket (walkerd ⇄ walkerctl): a listener bound to a
// path, the connections it accepts, and the client's connect. Descriptors are non-blocking and
// close-on-exec; writes use MSG_NOSIGNAL, because a client that hangs up must not kill the
// daemon with SIGPIPE. Non-copyable owners of their descriptors; streams are movable so that a
// server can keep them in a container.
#include <sys/types.h>

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "walker/hal/io_result.hpp"

namespace walker::hal {

/// Who is at the other end of a connection, as the kernel recorded it at connect() time.
///
/// The supplementary groups come from SO_PEERGROUPS (Linux ≥ 4.13), not from /proc/PID/status
/// "Groups:" nor getgrouplist(): both of those are read after the fact. getgrouplist() answers
/// from the group database, not from the peer's credentials (a user just removed from the group
/// keeps it in old sessions, a process that dropped its groups still "has" them) and may block
/// on NSS (LDAP) in the server's thread. /proc/PID/status is the process's real credentials,
/// but of whatever process has that pid when it is read — the peer may have exited and the pid
/// been reused, or changed credentials since — and it is invisible under hidepid / systemd's
/// ProtectProc. SO_PEERGROUPS is the same snapshot as SO_PEERCRED's uid and gid: atomic with
/// the connection. On a kernel without it, `groups` stays empty: only the primary gid counts
/// (fails closed).
struct PeerIdentity {
  pid_t pid = 0;              // of the connecting process (0 if it is in another pid namespace)
  uid_t uid = 0;              // effective uid at connect()
  gid_t gid = 0;              // effective gid at connect()
  std::vector<gid_t> groups;  // supplementary groups at connect()
};

/// A connected stream socket.
class UnixStream {
 public:
  UnixStream() = default;
  explicit UnixStream(int fd) noexcept : fd_(fd) {}
  ~UnixStream();
  UnixStream(UnixStream&& other) noexcept;
  UnixStream& operator=(UnixStream&& other) noexcept;
  UnixStream(const UnixStream&) = delete;
  UnixStream& operator=(const UnixStream&) = delete;

  /// kOk with bytes > 0, kWouldBlock, kClosed at end of stream or reset.
  IoResult read(std::span<std::uint8_t> into) noexcept;
  /// kOk with the bytes the kernel took (possibly fewer), kWouldBlock, kClosed when the peer
  /// went away.
  IoResult write(std::span<const std::uint8_t> bytes) noexcept;
  /// The peer's credentials; nullopt with `error` = errno when the kernel would not say.
  std::optional<PeerIdentity> peer(int& error) const;

  int fd() const noexcept { return fd_; }
  bool isOpen() const noexcept { return fd_ >= 0; }
  void close() noexcept;

 private:
  int fd_ = -1;
};

/// A listening socket bound to a filesystem path.
class UnixListener {
 public:
  UnixListener() = default;
  ~UnixListener();
  UnixListener(const UnixListener&) = delete;
  UnixListener& operator=(const UnixListener&) = delete;

  /// Binds `path` (which must not exist: see removeStaleSocket), gives the file `mode` and, when
  /// set, the group `group`, and only then listens — so nobody can connect before the file has
  /// its permissions. Returns "" or a message naming the path.
  std::string listen(const std::string& path, unsigned mode, std::optional<gid_t> group,
                     int backlog);
  /// The next pending connection (non-blocking, close-on-exec) into `out`; kWouldBlock when
  /// there is none; kError with the errno (EMFILE, ENOBUFS, ...) otherwise.
  IoResult accept(UnixStream& out) noexcept;
  /// Stops listening and removes the socket file — only while the path is still the socket this
  /// listener bound (same device and inode), never one somebody else put there since.
  void close() noexcept;

  int fd() const noexcept { return fd_; }
  const std::string& path() const noexcept { return path_; }

 private:
  int fd_ = -1;
  std::string path_;
  dev_t device_ = 0;
  ino_t inode_ = 0;
};

/// Connects to the socket at `path`, waiting up to `timeout_ms` while its listen backlog is
/// full. Returns 0 with a non-blocking `out`, or the errno (ENOENT: no such socket,
/// ECONNREFUSED: nobody listens, EACCES: no write permission, EAGAIN: timed out).
int connectUnix(const std::string& path, int timeout_ms, UnixStream& out) noexcept;

/// Removes a socket file that a dead process left at `path`. Call it only while holding the
/// path's instance lock (which proves no live server owns the file). Anything that is not a
/// socket is left alone and reported. Returns "" (removed, or nothing there) or the error.
std::string removeStaleSocket(const std::string& path);

}  // namespace walker::hal
