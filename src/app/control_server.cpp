#include "walker/app/control_server.hpp"

#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "walker/hal/clock.hpp"
#include "walker/hal/instance_lock.hpp"
#include "walker/hal/process_info.hpp"
#include "walker/hal/thread_start.hpp"
#include "walker/hal/unix_socket.hpp"
#include "walker/hal/wakeup_event.hpp"

namespace walker::app {

namespace {

// Why a connection ends. Only the client's faults are counted in the stats; a client that
// hangs up after its reply, or a server that stops, is the normal end.
enum class CloseReason : std::uint8_t {
  kNone,
  kHungUp,
  kGarbage,
  kOverlong,
  kStalled,
  kError,
};

// A connect storm must not starve the connections already served: at most this many accepts
// per wake-up; and after EMFILE-like failures the listener rests instead of spinning.
constexpr int kAcceptsPerWake = 32;
constexpr std::int64_t kAcceptPauseNs = 100'000'000;
constexpr int kBacklog = 64;
// One read per connection per wake-up, of at most this much: fair among flooding clients.
constexpr std::size_t kReadChunk = 4096;

struct Connection {
  hal::UnixStream stream;
  PeerCredentials peer{};
  std::array<char, kMaxControlLineBytes> line{};  // the request being received
  std::size_t line_length = 0;
  std::string output;  // replies not yet written, from output_sent on
  std::size_t output_sent = 0;
  std::int64_t pending_since_ns = 0;  // when output last went from empty to not empty
  bool reading = true;                // false after the peer's EOF or a closing error reply
  CloseReason reason = CloseReason::kNone;

  std::size_t unsent() const noexcept { return output.size() - output_sent; }
};

// Numbers only: a user-name lookup could block on NSS (LDAP) in the server's thread.
std::string describePeer(const PeerCredentials& p) {
  std::string text = "pid ";
  text += std::to_string(p.pid);
  text += " (uid ";
  text += std::to_string(p.uid);
  text += ", gid ";
  text += std::to_string(p.gid);
  text += ')';
  return text;
}

}  // namespace

class ControlServer::Loop {
 public:
  Loop(const ControlServerOptions& options, ControlHandler& handler,
       const std::function<void(const std::string&)>& log, Counters& counters)
      : options_(options), handler_(handler), log_(log), counters_(counters) {}

  /// Everything start() does before the thread runs; "" or the reason.
  std::string open();
  /// The thread: until stop() signals wakeup.
  void run() noexcept;
  void requestStop() noexcept { wakeup_.signal(); }
  /// After run() returned: closes the connections and the listener (removing the socket
  /// file), then releases the lock.
  void close() noexcept;

 private:
  void serveOnce();
  int pollTimeoutMs(std::int64_t now) const noexcept;
  void acceptPending(std::int64_t now);
  void reapHungUp(std::int64_t now);
  void service(Connection& c, short revents, std::int64_t now);
  void receive(Connection& c, std::int64_t now);
  void consume(Connection& c, std::span<const char> bytes, std::int64_t now);
  void onLine(Connection& c, std::string_view line, std::int64_t now);
  std::string answer(const ControlRequest& request, const PeerCredentials& peer);
  void queueReply(Connection& c, const std::string& reply, std::int64_t now);
  void flush(Connection& c);
  /// Sends `why` as a malformed-request reply, then closes once it is written.
  void closeAfterReply(Connection& c, CloseReason reason, const std::string& why, std::int64_t now);
  void finish(Connection& c, CloseReason reason, const std::string& why);
  bool mayMove(const hal::PeerIdentity& id) const noexcept;
  std::string refusal(ControlCommand command, const PeerCredentials& peer) const;
  void log(const std::string& message) noexcept;

  const ControlServerOptions& options_;
  ControlHandler& handler_;
  const std::function<void(const std::string&)>& log_;
  Counters& counters_;
  std::optional<hal::InstanceLock> lock_;
  hal::UnixListener listener_;
  hal::WakeupEvent wakeup_;
  hal::MonotonicClock clock_;
  std::optional<gid_t> group_;
  uid_t own_uid_ = 0;
  std::vector<Connection> connections_;
  std::vector<pollfd> fds_;
  std::int64_t accept_paused_until_ns_ = 0;
  bool stopping_ = false;
};

std::string ControlServer::Loop::open() {
  const std::string& path = options_.path;
  if (path.empty()) return "control socket: no path configured";
  if (options_.mode > 0777) return "control socket " + path + ": mode must be at most 0777";
  if (options_.max_clients == 0) return "control socket " + path + ": max_clients must be >= 1";
  if (options_.max_reply_bytes < kMaxControlLineBytes)
    return "control socket " + path +
           ": max_reply_bytes must be >= " + std::to_string(kMaxControlLineBytes);
  if (options_.stalled_reply_timeout_ms <= 0)
    return "control socket " + path + ": stalled_reply_timeout_ms must be > 0";
  if (!options_.group.empty()) {
    std::string error;
    group_ = hal::lookupGroup(options_.group, error);
    if (!group_) return "control socket " + path + ": " + error;
  }
  // The lock proves that no live walkerd serves this path; only then is a socket file there a
  // dead daemon's, safe to remove.
  auto locked = hal::InstanceLock::acquireFile(path + ".lock", path);
  if (!locked.lock) return locked.error;
  lock_ = std::move(locked.lock);
  if (auto e = hal::removeStaleSocket(path); !e.empty()) return e;
  if (auto e = listener_.listen(path, options_.mode, group_, kBacklog); !e.empty()) return e;
  if (auto e = wakeup_.open(); !e.empty()) return "control socket " + path + ": " + e;
  own_uid_ = ::geteuid();
  return {};
}

void ControlServer::Loop::close() noexcept {
  for (auto& c : connections_)
    c.stream.close();
  connections_.clear();
  counters_.connected = 0;
  listener_.close();
  lock_.reset();
}

void ControlServer::Loop::run() noexcept {
  while (!stopping_) {
    try {
      serveOnce();
    } catch (const std::exception& e) {  // allocation failure: the server goes on
      ++counters_.errors;
      log(std::string("control socket: ") + e.what());
    }
  }
}

void ControlServer::Loop::serveOnce() {
  const std::int64_t before = clock_.nowNs();
  fds_.clear();
  fds_.push_back({wakeup_.fd(), POLLIN, 0});
  // A negative descriptor is skipped by poll(): the listener rests while accepting is paused.
  fds_.push_back({before >= accept_paused_until_ns_ ? listener_.fd() : -1, POLLIN, 0});
  for (const auto& c : connections_) {
    const short events = static_cast<short>((c.reading ? POLLIN : 0) | (c.unsent() ? POLLOUT : 0));
    fds_.push_back({c.stream.fd(), events, 0});
  }
  const int n = ::poll(fds_.data(), fds_.size(), pollTimeoutMs(before));
  if (n < 0 && errno != EINTR) {
    ++counters_.errors;
    log(hal::describeErrno("control socket: poll", errno));
  }
  if (fds_[0].revents != 0) {
    stopping_ = true;
    return;
  }
  const std::int64_t now = clock_.nowNs();
  for (std::size_t i = 0; i < connections_.size(); ++i)
    service(connections_[i], n > 0 ? fds_[i + 2].revents : 0, now);
  std::erase_if(connections_, [](const Connection& c) { return !c.stream.isOpen(); });
  counters_.connected = connections_.size();
  if (n > 0 && (fds_[1].revents & POLLIN) != 0) acceptPending(now);
}

int ControlServer::Loop::pollTimeoutMs(std::int64_t now) const noexcept {
  std::int64_t wake = -1;
  const auto earlier = [&wake](std::int64_t t) { wake = wake < 0 ? t : std::min(wake, t); };
  const std::int64_t timeout_ns = std::int64_t{options_.stalled_reply_timeout_ms} * 1'000'000;
  for (const auto& c : connections_)
    if (c.unsent() > 0) earlier(c.pending_since_ns + timeout_ns);
  if (now < accept_paused_until_ns_) earlier(accept_paused_until_ns_);
  if (wake < 0) return -1;
  // Rounded up, so that a wake-up never comes before the deadline it waits for.
  return static_cast<int>(std::clamp<std::int64_t>((wake - now + 999'999) / 1'000'000, 0, 60'000));
}

void ControlServer::Loop::acceptPending(std::int64_t now) {
  for (int i = 0; i < kAcceptsPerWake; ++i) {
    hal::UnixStream stream;
    const hal::IoResult r = listener_.accept(stream);
    if (r.status == hal::IoStatus::kWouldBlock) return;
    if (!r.ok()) {
      ++counters_.errors;
      log(hal::describeErrno("control socket: accept", r.error));
      accept_paused_until_ns_ = now + kAcceptPauseNs;  // EMFILE and friends: rest, not spin
      return;
    }
    ++counters_.accepted;
    int error = 0;
    const auto id = stream.peer(error);
    if (!id) {
      ++counters_.errors;
      log(hal::describeErrno("control socket: SO_PEERCRED", error));
      continue;
    }
    const PeerCredentials peer{id->pid, id->uid, id->gid, mayMove(*id)};
    if (connections_.size() >= options_.max_clients) reapHungUp(now);
    if (connections_.size() >= options_.max_clients) {
      ++counters_.closed_too_many;
      const std::string why = "too many clients (" + std::to_string(connections_.size()) +
                              " connected, at most " + std::to_string(options_.max_clients) + ")";
      log("control socket: refused a connection from " + describePeer(peer) + ": " + why);
      // Best effort: the new socket's buffer is empty, so the one line fits unless the peer
      // is already gone.
      const std::string reply = controlErrorReply(why) + "\n";
      stream.write({reinterpret_cast<const std::uint8_t*>(reply.data()), reply.size()});
      continue;
    }
    Connection c;
    c.stream = std::move(stream);
    c.peer = peer;
    connections_.push_back(std::move(c));
  }
}

void ControlServer::Loop::reapHungUp(std::int64_t now) {
  // A client that asked, read its reply and closed may still be in the list (its EOF not yet
  // read) when it connects again: look now, so that only live connections hold places.
  std::vector<pollfd> fds;
  for (const auto& c : connections_)
    fds.push_back({c.stream.fd(), POLLIN, 0});
  if (::poll(fds.data(), fds.size(), 0) <= 0) return;
  for (std::size_t i = 0; i < connections_.size(); ++i)
    if (fds[i].revents != 0) service(connections_[i], fds[i].revents, now);
  std::erase_if(connections_, [](const Connection& c) { return !c.stream.isOpen(); });
  counters_.connected = connections_.size();
}

void ControlServer::Loop::service(Connection& c, short revents, std::int64_t now) {
  if ((revents & POLLNVAL) != 0) {
    finish(c, CloseReason::kError, "descriptor became invalid");
    return;
  }
  if (c.reading && (revents & (POLLIN | POLLHUP | POLLERR)) != 0) receive(c, now);
  if (c.stream.isOpen() && c.unsent() > 0) flush(c);
  if (!c.stream.isOpen()) return;
  const std::int64_t timeout_ns = std::int64_t{options_.stalled_reply_timeout_ms} * 1'000'000;
  if (c.unsent() > 0 && now - c.pending_since_ns > timeout_ns) {
    finish(c, CloseReason::kStalled,
           "a reply unsent for more than " + std::to_string(options_.stalled_reply_timeout_ms) +
               " ms (" + std::to_string(c.unsent()) + " bytes)");
  } else if (!c.reading && c.unsent() == 0) {
    finish(c, c.reason == CloseReason::kNone ? CloseReason::kHungUp : c.reason, {});
  }
}

void ControlServer::Loop::receive(Connection& c, std::int64_t now) {
  std::array<char, kReadChunk> chunk;
  const hal::IoResult r =
      c.stream.read({reinterpret_cast<std::uint8_t*>(chunk.data()), chunk.size()});
  if (r.ok()) {
    consume(c, {chunk.data(), r.bytes}, now);
  } else if (r.status == hal::IoStatus::kClosed) {
    c.reading = false;  // EOF: the replies already queued are still delivered (`echo | socat`)
  } else if (r.status == hal::IoStatus::kError) {
    ++counters_.errors;
    finish(c, CloseReason::kError, hal::describeErrno("read", r.error));
  }
}

void ControlServer::Loop::consume(Connection& c, std::span<const char> bytes, std::int64_t now) {
  for (const char b : bytes) {
    if (!c.reading || !c.stream.isOpen()) return;  // closed by an earlier line of this chunk
    if (b == '\n') {
      onLine(c, {c.line.data(), c.line_length}, now);
      c.line_length = 0;
    } else if (c.line_length + 1 == kMaxControlLineBytes) {
      // The line with its newline would exceed kMaxControlLineBytes.
      const std::string why = "request longer than " + std::to_string(kMaxControlLineBytes - 1) +
                              " bytes without a newline";
      ++counters_.closed_overlong;
      closeAfterReply(c, CloseReason::kOverlong, why, now);
    } else {
      c.line[c.line_length++] = b;
    }
  }
}

void ControlServer::Loop::onLine(Connection& c, std::string_view line, std::int64_t now) {
  std::string error;
  const auto request = parseControlRequest(line, error);
  if (!request) {
    ++counters_.closed_garbage;
    closeAfterReply(c, CloseReason::kGarbage, error, now);
    return;
  }
  ++counters_.requests;
  if (movesTheRobot(request->command) && !c.peer.may_move) {
    ++counters_.refused_permission;
    const std::string why = refusal(request->command, c.peer);
    log("control socket: refused \"" + std::string(toString(request->command)) + "\" from " +
        describePeer(c.peer) + ": " + why);
    queueReply(c, controlErrorReply("permission denied: " + why), now);
    return;
  }
  queueReply(c, answer(*request, c.peer), now);
}

std::string ControlServer::Loop::answer(const ControlRequest& request,
                                        const PeerCredentials& peer) {
  const std::string what = "the reply to \"" + std::string(toString(request.command)) + "\"";
  std::string reply;
  try {
    reply = handler_.handle(request, peer);
  } catch (const std::exception& e) {
    ++counters_.errors;
    log("control socket: " + what + " failed: " + e.what());
    return controlErrorReply(std::string("internal error: ") + e.what());
  }
  std::string fault;
  if (reply.size() < 2 || reply.front() != '{' || reply.back() != '}')
    fault = what + " is not a JSON object";
  else if (reply.find_first_of("\r\n") != std::string::npos)
    fault = what + " spans more than one line";
  else if (reply.size() + 1 > options_.max_reply_bytes)
    fault = what + " has " + std::to_string(reply.size()) + " bytes, more than max_reply_bytes " +
            std::to_string(options_.max_reply_bytes);
  if (fault.empty()) return reply;
  ++counters_.errors;
  log("control socket: handler error: " + fault);
  return controlErrorReply("internal error: " + fault);
}

void ControlServer::Loop::queueReply(Connection& c, const std::string& reply, std::int64_t now) {
  if (!c.stream.isOpen()) return;
  const std::size_t unsent = c.unsent();
  if (unsent + reply.size() + 1 > options_.max_reply_bytes) {
    finish(c, CloseReason::kStalled,
           "output buffer full (" + std::to_string(unsent) + " bytes unsent, at most " +
               std::to_string(options_.max_reply_bytes) + ")");
    return;
  }
  c.output.erase(0, c.output_sent);
  c.output_sent = 0;
  c.output += reply;
  c.output += '\n';
  if (unsent == 0) c.pending_since_ns = now;
}

void ControlServer::Loop::flush(Connection& c) {
  while (c.unsent() > 0) {
    const hal::IoResult r = c.stream.write(
        {reinterpret_cast<const std::uint8_t*>(c.output.data()) + c.output_sent, c.unsent()});
    if (r.ok()) {
      c.output_sent += r.bytes;
    } else if (r.status == hal::IoStatus::kWouldBlock) {
      return;
    } else {  // the peer went away with replies unread: its business, not a server fault
      finish(c, c.reason == CloseReason::kNone ? CloseReason::kHungUp : c.reason, {});
      return;
    }
  }
  c.output.clear();
  c.output_sent = 0;
}

void ControlServer::Loop::closeAfterReply(Connection& c, CloseReason reason, const std::string& why,
                                          std::int64_t now) {
  log("control socket: closing the connection of " + describePeer(c.peer) + ": " + why);
  // The reason first: the connection is counted once, under it, even if the reply does not fit.
  c.reason = reason;
  c.reading = false;  // nothing more is read; the error reply is flushed, then it closes
  queueReply(c, controlErrorReply(why, true), now);
}

void ControlServer::Loop::finish(Connection& c, CloseReason reason, const std::string& why) {
  if (!c.stream.isOpen()) return;
  c.stream.close();
  if (reason == CloseReason::kStalled && c.reason == CloseReason::kNone) {
    ++counters_.closed_stalled;
    log("control socket: closed the connection of " + describePeer(c.peer) + ": stalled: " + why);
  } else if (reason == CloseReason::kError) {
    log("control socket: closed the connection of " + describePeer(c.peer) + ": " + why);
  }
  c.reason = reason;
}

bool ControlServer::Loop::mayMove(const hal::PeerIdentity& id) const noexcept {
  if (id.uid == 0 || id.uid == own_uid_) return true;
  if (!group_) return false;
  return id.gid == *group_ ||
         std::find(id.groups.begin(), id.groups.end(), *group_) != id.groups.end();
}

std::string ControlServer::Loop::refusal(ControlCommand command,
                                         const PeerCredentials& peer) const {
  // Appended step by step: GCC 12's -Wrestrict misfires on "literal" + temporary.
  std::string why = "\"";
  why += toString(command);
  why += "\" moves the walker and needs root or walkerd's user (uid ";
  why += std::to_string(own_uid_);
  why += ')';
  if (group_) why += " or a member of group \"" + options_.group + "\"";
  why += "; uid ";
  why += std::to_string(peer.uid);
  why += " (pid ";
  why += std::to_string(peer.pid);
  why += ") is none of these";
  return why;
}

void ControlServer::Loop::log(const std::string& message) noexcept {
  if (!log_) return;
  try {
    log_(message);
  } catch (...) {  // a failing logger must not take the control socket down
  }
}

ControlServer::ControlServer(ControlServerOptions options, ControlHandler& handler,
                             std::function<void(const std::string&)> log)
    : options_(std::move(options)), handler_(handler), log_(std::move(log)) {}

ControlServer::~ControlServer() {
  stop();
}

std::string ControlServer::start() {
  if (thread_.joinable()) return "control socket " + options_.path + ": already started";
  auto loop = std::make_unique<Loop>(options_, handler_, log_, counters_);
  if (auto e = loop->open(); !e.empty()) return e;  // the Loop's destructor undoes open()
  try {
    thread_ = hal::startThread("its thread", [l = loop.get()] { l->run(); });
  } catch (const std::runtime_error& e) {
    return "control socket " + options_.path + ": " + e.what();
  }
  loop_ = std::move(loop);
  return {};
}

void ControlServer::stop() {
  if (thread_.joinable()) {
    loop_->requestStop();
    thread_.join();
  }
  if (loop_) loop_->close();
  loop_.reset();
}

ControlServerStats ControlServer::stats() const noexcept {
  ControlServerStats s;
  s.accepted = counters_.accepted;
  s.requests = counters_.requests;
  s.refused_permission = counters_.refused_permission;
  s.closed_garbage = counters_.closed_garbage;
  s.closed_overlong = counters_.closed_overlong;
  s.closed_stalled = counters_.closed_stalled;
  s.closed_too_many = counters_.closed_too_many;
  s.errors = counters_.errors;
  s.connected = counters_.connected;
  return s;
}

}  // namespace walker::app
