#include "walker/app/control_client.hpp"

#include <poll.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>

#include "walker/app/control_protocol.hpp"
#include "walker/hal/clock.hpp"
#include "walker/hal/process_info.hpp"
#include "walker/hal/unix_socket.hpp"

namespace walker::app {

namespace {

// Far above any reply a daemon sends (its max_reply_bytes defaults to 64 KiB); only a broken
// peer streaming without a newline reaches it.
constexpr std::size_t kMaxReplyBytes = 1 << 20;

std::string permissionDenied(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    return "permission denied on the control socket " + path +
           " (its directory is closed to this user: run as root or as walkerd's group)";
  char mode[8];
  std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
  const std::string group = hal::groupName(st.st_gid);
  return "permission denied on the control socket " + path + " (owner " + hal::userName(st.st_uid) +
         ", group " + group + ", mode " + mode + "): run as root or as a member of group " + group;
}

std::string connectFailure(const std::string& path, int error, int timeout_ms) {
  switch (error) {
    case ENOENT:
      return "walkerd is not running (no control socket at " + path + ")";
    case ECONNREFUSED:
      return "walkerd is not running (nothing listens on the control socket at " + path + ")";
    case EACCES:
    case EPERM:
      return permissionDenied(path);
    case EAGAIN:
      return "walkerd did not accept the connection within " + std::to_string(timeout_ms) +
             " ms (" + path + ")";
    case ENAMETOOLONG:
      return path + ": too long for a Unix socket path";
    default:
      return hal::describeErrno("cannot connect to the control socket " + path, error);
  }
}

/// Waits until `fd` is ready for `events` or the deadline passes; false on timeout.
bool waitUntil(int fd, short events, std::int64_t deadline_ns, hal::Clock& clock) {
  for (;;) {
    const std::int64_t left_ns = deadline_ns - clock.nowNs();
    if (left_ns <= 0) return false;
    pollfd p{fd, events, 0};
    const int n = ::poll(&p, 1, static_cast<int>((left_ns + 999'999) / 1'000'000));
    if (n > 0) return true;
    if (n < 0 && errno != EINTR) return false;
  }
}

}  // namespace

std::optional<std::string> requestDaemon(const std::string& socket_path,
                                         std::string_view request_line, std::string& error,
                                         int timeout_ms) {
  if (request_line.find('\n') != std::string_view::npos) {
    error = "a request is one line: it must not contain a newline";
    return std::nullopt;
  }
  if (request_line.size() >= kMaxControlLineBytes) {
    error = "request of " + std::to_string(request_line.size()) + " bytes is too long (at most " +
            std::to_string(kMaxControlLineBytes - 1) + ")";
    return std::nullopt;
  }
  hal::MonotonicClock clock;
  const std::int64_t deadline_ns = clock.nowNs() + std::int64_t{timeout_ms} * 1'000'000;
  const std::string timed_out = "walkerd did not answer \"" + std::string(request_line) +
                                "\" within " + std::to_string(timeout_ms) + " ms (" + socket_path +
                                ")";
  hal::UnixStream stream;
  if (const int e = hal::connectUnix(socket_path, timeout_ms, stream); e != 0) {
    error = connectFailure(socket_path, e, timeout_ms);
    return std::nullopt;
  }

  const std::string request = std::string(request_line) + "\n";
  std::size_t sent = 0;
  while (sent < request.size()) {
    const hal::IoResult r = stream.write(
        {reinterpret_cast<const std::uint8_t*>(request.data()) + sent, request.size() - sent});
    if (r.ok()) {
      sent += r.bytes;
    } else if (r.status == hal::IoStatus::kWouldBlock) {
      if (!waitUntil(stream.fd(), POLLOUT, deadline_ns, clock)) {
        error = timed_out;
        return std::nullopt;
      }
    } else {
      // Closed on us (a server refusing one client too many writes its reason first and
      // hangs up): whatever it wrote is still there to read.
      break;
    }
  }

  std::string reply;
  std::uint8_t chunk[4096];
  for (;;) {
    const hal::IoResult r = stream.read(chunk);
    if (r.ok()) {
      reply.append(reinterpret_cast<const char*>(chunk), r.bytes);
      if (const auto end = reply.find('\n'); end != std::string::npos) {
        reply.resize(end);
        return reply;
      }
      if (reply.size() > kMaxReplyBytes) {
        error = "walkerd's reply exceeds " + std::to_string(kMaxReplyBytes) +
                " bytes without a newline (" + socket_path + ")";
        return std::nullopt;
      }
    } else if (r.status == hal::IoStatus::kWouldBlock) {
      if (!waitUntil(stream.fd(), POLLIN, deadline_ns, clock)) {
        error = timed_out;
        return std::nullopt;
      }
    } else {
      error = reply.empty() ? "walkerd closed the connection without replying (" + socket_path + ")"
                            : "walkerd closed the connection in the middle of its reply (" +
                                  socket_path + ")";
      return std::nullopt;
    }
  }
}

}  // namespace walker::app
