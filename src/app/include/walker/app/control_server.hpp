#pragma once
// The control socket's server (docs/daemon.md, "Control socket"): a Unix stream socket that
// walkerctl talks to, served by its own thread with poll(). The daemon plugs its handler in and
// answers from a lock-free snapshot of the loop; the real-time loop never touches the socket.
//
// Every misbehaving client costs only its own connection, which is closed and counted by
// reason: garbage (a byte that is not printable ASCII, a line that does not parse), an
// over-long request (kMaxControlLineBytes without a newline), a client that does not read its
// replies (its output buffer full, or a reply pending longer than the stall timeout), one
// connection too many. Requests that move the walker are allowed only to uid 0, to the
// daemon's own uid and to members of the control group (SO_PEERCRED and SO_PEERGROUPS: see
// hal/unix_socket.hpp for why not /proc or getgrouplist); everybody else who may connect gets
// {"ok":false,"error":"permission denied: ..."}, counted and reported to the log callback.
//
// The socket file is created with `mode` and `group` and guarded by an instance lock on
// "<path>.lock": a stale socket file of a dead daemon is removed, a live one never.
#include <sys/types.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "walker/app/control_protocol.hpp"

namespace walker::app {

struct PeerCredentials {
  pid_t pid;
  uid_t uid;
  gid_t gid;
  bool may_move;  // root, walkerd's uid, or in the control group (primary or supplementary)
};

class ControlHandler {
 public:
  virtual ~ControlHandler() = default;
  /// On the server thread. Returns the reply's JSON object text (one line, no newline). An
  /// exception, or a reply that spans lines or exceeds max_reply_bytes, becomes an
  /// {"ok":false} reply and is counted in `errors`.
  virtual std::string handle(const ControlRequest& request, const PeerCredentials& peer) = 0;
};

struct ControlServerOptions {
  std::string path;                     // daemon.control_socket
  std::string group;                    // daemon.control_group ("" = no group: root and own uid)
  unsigned mode = 0660;                 // of the socket file
  std::size_t max_clients = 16;         // connections at once; one more is refused and closed
  std::size_t max_reply_bytes = 65536;  // a connection's unsent replies at most
  int stalled_reply_timeout_ms = 2000;  // a reply unsent for longer closes the connection
};

/// Counters since the server was constructed; readable from any thread.
struct ControlServerStats {
  std::uint64_t accepted = 0;            // connections accepted (including those refused)
  std::uint64_t requests = 0;            // well-formed requests (permission refusals too)
  std::uint64_t refused_permission = 0;  // moving requests from peers that may not move
  std::uint64_t closed_garbage = 0;      // non-ASCII byte or a line that does not parse
  std::uint64_t closed_overlong = 0;     // kMaxControlLineBytes without a newline
  std::uint64_t closed_stalled = 0;      // output buffer full, or a reply pending too long
  std::uint64_t closed_too_many = 0;     // beyond max_clients
  std::uint64_t errors = 0;              // accept/peer-credential failures, handler failures
  std::uint64_t connected = 0;           // open connections now
};

class ControlServer {
 public:
  ControlServer(ControlServerOptions options, ControlHandler& handler,
                std::function<void(const std::string&)> log = {});
  ~ControlServer();                              // stop()
  ControlServer(const ControlServer&) = delete;  // owns a thread, a socket and a lock
  ControlServer& operator=(const ControlServer&) = delete;

  /// Resolves the group, takes the socket's instance lock, removes a stale socket file, binds
  /// and starts the thread. Returns "" on success, else the reason naming the path, the group
  /// or the holder of the lock ("/run/walkerd/control.sock is held by walkerd (pid 1234)").
  std::string start();
  /// Stops the thread (joins), closes every connection, removes the socket file, releases the
  /// lock. Idempotent.
  void stop();
  ControlServerStats stats() const noexcept;

  /// The counters behind stats(), written by the server thread only.
  struct Counters {
    std::atomic<std::uint64_t> accepted{0}, requests{0}, refused_permission{0}, closed_garbage{0},
        closed_overlong{0}, closed_stalled{0}, closed_too_many{0}, errors{0}, connected{0};
  };
  class Loop;  // the server thread: socket, connections, buffers (control_server.cpp)

 private:
  ControlServerOptions options_;
  ControlHandler& handler_;
  std::function<void(const std::string&)> log_;
  Counters counters_;
  std::unique_ptr<Loop> loop_;
  std::thread thread_;
};

}  // namespace walker::app
