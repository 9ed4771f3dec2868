// The control socket over real Unix sockets in a temp dir: requests and replies, many clients
// at once, every kind of misbehaving client closed and counted while the others are served,
// peer-credential permission checks from forked children with other uids and groups, the
// socket file's mode and group, the instance lock, and the client's error messages.
#include "walker/app/control_server.hpp"

#include <grp.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "other_user.hpp"
#include "walker/app/control_client.hpp"
#include "walker/hal/unix_socket.hpp"

namespace walker::app {
namespace {

using nlohmann::json;

/// Waits (bounded, for a busy machine) until `condition` holds; true if it did.
bool eventually(const std::function<bool()>& condition) {
  for (int i = 0; i < 20000; ++i) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return condition();
}

/// Answers {"ok":true,"command":"<request>","may_move":...,"n":<calls>}, or misbehaves on
/// request: throws, replies over two lines, or replies with `big_reply_bytes` of padding.
class TestHandler final : public ControlHandler {
 public:
  std::string handle(const ControlRequest& request, const PeerCredentials& peer) override {
    const auto n = ++calls;
    if (throw_on == request.command) throw std::runtime_error("handler exploded");
    if (two_lines_on == request.command) return "{\"ok\":true,\n\"x\":1}";
    json reply = {{"ok", true},
                  {"command", toString(request.command)},
                  {"may_move", peer.may_move},
                  {"uid", peer.uid},
                  {"n", n}};
    if (big_reply_bytes > 0) reply["padding"] = std::string(big_reply_bytes, 'x');
    return reply.dump();
  }
  std::atomic<int> calls{0};
  std::optional<ControlCommand> throw_on, two_lines_on;
  std::size_t big_reply_bytes = 0;
};

/// A client speaking raw bytes, to misbehave as no well-written client would.
class RawClient {
 public:
  explicit RawClient(const std::string& path) { error = hal::connectUnix(path, 5000, stream); }
  bool send(std::string_view bytes) {
    std::size_t sent = 0;
    while (sent < bytes.size()) {
      const auto r = stream.write(
          {reinterpret_cast<const std::uint8_t*>(bytes.data()) + sent, bytes.size() - sent});
      if (r.ok()) {
        sent += r.bytes;
      } else if (r.status == hal::IoStatus::kWouldBlock) {
        pollfd p{stream.fd(), POLLOUT, 0};
        if (::poll(&p, 1, 10000) <= 0) return false;
      } else {
        return false;
      }
    }
    return true;
  }
  /// The next reply line; nullopt at end of stream (or after 10 s of silence).
  std::optional<std::string> readLine() {
    for (;;) {
      if (const auto end = pending.find('\n'); end != std::string::npos) {
        std::string line = pending.substr(0, end);
        pending.erase(0, end + 1);
        return line;
      }
      std::uint8_t buf[4096];
      const auto r = stream.read(buf);
      if (r.ok()) {
        pending.append(reinterpret_cast<const char*>(buf), r.bytes);
      } else if (r.status == hal::IoStatus::kWouldBlock) {
        pollfd p{stream.fd(), POLLIN, 0};
        if (::poll(&p, 1, 10000) <= 0) return std::nullopt;
      } else {
        return std::nullopt;
      }
    }
  }
  int error = 0;
  hal::UnixStream stream;
  std::string pending;
};

class ControlServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = test::makeTempDir("control_server");
    ASSERT_FALSE(dir.empty());
    options.path = dir + "/control.sock";
  }
  void start() {
    server.emplace(options, handler, [this](const std::string& line) {
      const std::lock_guard<std::mutex> guard(log_mutex);
      log.push_back(line);
    });
    ASSERT_EQ(server->start(), "");
  }
  json ask(std::string_view request) {
    std::string error;
    const auto reply = requestDaemon(options.path, request, error, 10000);
    EXPECT_TRUE(reply) << error;
    return reply ? json::parse(*reply) : json{{"ok", false}, {"error", error}};
  }
  bool logged(const std::string& part) {
    const std::lock_guard<std::mutex> guard(log_mutex);
    for (const auto& line : log)
      if (line.find(part) != std::string::npos) return true;
    return false;
  }

  std::string dir;
  ControlServerOptions options;
  TestHandler handler;
  std::optional<ControlServer> server;
  std::mutex log_mutex;
  std::vector<std::string> log;
};

TEST_F(ControlServerTest, EveryRequestGetsTheHandlersReply) {
  start();
  for (const char* request : {"status", "mode track", "mode active", "mode stop", "arm", "disarm",
                              "reset-fault", "telemetry", "ping"}) {
    const json reply = ask(request);
    EXPECT_EQ(reply["ok"], true) << request;
    EXPECT_EQ(reply["command"], request);
    EXPECT_EQ(reply["may_move"], true) << "the test runs as the daemon's own user";
  }
  const auto s = server->stats();
  EXPECT_EQ(s.accepted, 9u);
  EXPECT_EQ(s.requests, 9u);
  EXPECT_EQ(s.errors, 0u);
  EXPECT_EQ(handler.calls, 9);
}

TEST_F(ControlServerTest, PipelinedAndSplitRequestsAreAnsweredInOrder) {
  start();
  RawClient c(options.path);
  ASSERT_EQ(c.error, 0);
  ASSERT_TRUE(c.send("status\nping\r\nMODE  stop\nsta"));
  EXPECT_EQ(json::parse(c.readLine().value())["command"], "status");
  EXPECT_EQ(json::parse(c.readLine().value())["command"], "ping");
  EXPECT_EQ(json::parse(c.readLine().value())["command"], "mode stop");
  ASSERT_TRUE(c.send("tus\n"));
  EXPECT_EQ(json::parse(c.readLine().value())["command"], "status");
  EXPECT_EQ(server->stats().requests, 4u);
}

TEST_F(ControlServerTest, AClientThatHalfClosesStillGetsItsReply) {
  start();
  RawClient c(options.path);
  ASSERT_TRUE(c.send("ping\n"));
  ASSERT_EQ(::shutdown(c.stream.fd(), SHUT_WR), 0);  // as `echo ping | socat - UNIX:...`
  EXPECT_EQ(json::parse(c.readLine().value())["command"], "ping");
  EXPECT_FALSE(c.readLine());  // and then the server closes
}

TEST_F(ControlServerTest, ManyConcurrentClientsAreAllAnswered) {
  start();
  constexpr int kThreads = 12, kEach = 40;
  std::atomic<int> good{0};
  std::vector<std::thread> clients;
  for (int t = 0; t < kThreads; ++t)
    clients.emplace_back([&] {
      for (int i = 0; i < kEach; ++i) {
        std::string error;
        const auto reply = requestDaemon(options.path, "status", error, 20000);
        if (reply && json::parse(*reply)["ok"] == true) ++good;
      }
    });
  for (auto& t : clients)
    t.join();
  EXPECT_EQ(good, kThreads * kEach);
  EXPECT_EQ(server->stats().requests, static_cast<std::uint64_t>(kThreads * kEach));
  EXPECT_EQ(server->stats().closed_too_many, 0u);
}

TEST_F(ControlServerTest, GarbageIsAnsweredThenClosedAndCountedNothingAfterItIsRead) {
  start();
  RawClient binary(options.path);
  ASSERT_TRUE(binary.send("\xFF\xFE\x01\n"));
  const json reply = json::parse(binary.readLine().value());
  EXPECT_EQ(reply["ok"], false);
  EXPECT_EQ(reply["malformed"], true);
  EXPECT_EQ(reply["error"], "byte 0xFF at offset 0 is not printable ASCII");
  EXPECT_FALSE(binary.readLine());

  RawClient unknown(options.path);
  ASSERT_TRUE(unknown.send("jump\nstatus\n"));  // the line after the garbage is never run
  EXPECT_EQ(json::parse(unknown.readLine().value())["error"].get<std::string>().substr(0, 22),
            "unknown request \"jump\"");
  EXPECT_FALSE(unknown.readLine());

  EXPECT_EQ(ask("ping")["ok"], true);  // the server is unaffected
  const auto s = server->stats();
  EXPECT_EQ(s.closed_garbage, 2u);
  EXPECT_EQ(s.requests, 1u);
  EXPECT_EQ(handler.calls, 1);
  EXPECT_TRUE(logged("unknown request \"jump\""));
}

TEST_F(ControlServerTest, AnOverlongRequestIsClosedAndCountedAndTheLongestLegalOneIsNot) {
  start();
  RawClient legal(options.path);
  ASSERT_TRUE(legal.send("status" + std::string(249, ' ') + "\n"));  // 256 bytes with '\n'
  EXPECT_EQ(json::parse(legal.readLine().value())["command"], "status");

  RawClient overlong(options.path);
  ASSERT_TRUE(overlong.send("status" + std::string(250, ' ')));  // 256 bytes, no newline yet
  const json reply = json::parse(overlong.readLine().value());
  EXPECT_EQ(reply["error"], "request longer than 255 bytes without a newline");
  EXPECT_EQ(reply["malformed"], true);
  EXPECT_FALSE(overlong.readLine());

  const auto s = server->stats();
  EXPECT_EQ(s.closed_overlong, 1u);
  EXPECT_EQ(s.closed_garbage, 0u);
  EXPECT_EQ(s.requests, 1u);
}

TEST_F(ControlServerTest, AFloodingClientThatNeverReadsIsClosedAsStalledOthersAreServed) {
  options.max_reply_bytes = 8192;
  options.stalled_reply_timeout_ms = 600000;  // only the full output buffer can close it here
  start();
  RawClient flood(options.path);
  ASSERT_EQ(flood.error, 0);
  std::string burst;
  for (int i = 0; i < 100; ++i)
    burst += "status\n";
  int bursts = 0, served = 0;
  // Counted, not timed: the flood goes on until the server hangs up on it (bounded); after
  // each burst another client is served. The first burst's replies (< 8 KiB) cannot overflow
  // the buffer, so at least one ping falls inside the flood.
  while (bursts < 20000) {
    const auto r =
        flood.stream.write({reinterpret_cast<const std::uint8_t*>(burst.data()), burst.size()});
    if (r.status == hal::IoStatus::kClosed || r.status == hal::IoStatus::kError) break;
    if (r.status == hal::IoStatus::kWouldBlock) {
      pollfd p{flood.stream.fd(), POLLOUT, 0};
      ::poll(&p, 1, 100);
    }
    ++bursts;
    if (ask("ping")["ok"] == true) ++served;
  }
  EXPECT_LT(bursts, 20000) << "the flooding client was never closed";
  std::printf("flood: %d bursts of 100 requests, %d pings served in between\n", bursts, served);
  EXPECT_GE(served, 1);
  EXPECT_EQ(served, bursts);
  EXPECT_EQ(ask("ping")["ok"], true);
  EXPECT_TRUE(eventually([&] { return server->stats().closed_stalled == 1; }));
  // The count comes first, the log line just after it, both on the server's thread.
  EXPECT_TRUE(eventually([&] { return logged("stalled: output buffer full"); }));
  EXPECT_EQ(server->stats().errors, 0u);
}

TEST_F(ControlServerTest, AReplyLeftUnreadPastTheTimeoutClosesTheConnectionAsStalled) {
  // One request whose reply is larger than the kernel's socket buffer, never read: a part of
  // it stays in the server's output buffer, which then never drains.
  std::size_t kernel_buffer = 212992;
  std::ifstream("/proc/sys/net/core/wmem_default") >> kernel_buffer;
  handler.big_reply_bytes = 4 * kernel_buffer;
  options.max_reply_bytes = 8 * kernel_buffer;
  options.stalled_reply_timeout_ms = 50;
  start();
  RawClient reader_that_never_reads(options.path);
  ASSERT_TRUE(reader_that_never_reads.send("status\n"));
  EXPECT_TRUE(eventually([&] { return server->stats().closed_stalled == 1; }));
  EXPECT_TRUE(eventually([&] { return logged("stalled: a reply unsent for more than 50 ms"); }));
  handler.big_reply_bytes = 0;
  EXPECT_EQ(ask("ping")["ok"], true);
}

TEST_F(ControlServerTest, OneClientTooManyIsToldWhyAndClosedAFreedPlaceIsReused) {
  options.max_clients = 3;
  start();
  std::vector<std::unique_ptr<RawClient>> idle;
  for (int i = 0; i < 3; ++i) {
    idle.push_back(std::make_unique<RawClient>(options.path));
    ASSERT_TRUE(idle.back()->send("ping\n"));
    ASSERT_TRUE(idle.back()->readLine());  // accepted and served: it holds a place
  }
  RawClient extra(options.path);
  ASSERT_EQ(extra.error, 0);
  const json reply = json::parse(extra.readLine().value());
  EXPECT_EQ(reply["error"], "too many clients (3 connected, at most 3)");
  EXPECT_FALSE(extra.readLine());
  EXPECT_EQ(server->stats().closed_too_many, 1u);

  idle.pop_back();
  EXPECT_TRUE(eventually([&] { return server->stats().connected == 2; }));
  EXPECT_EQ(ask("status")["ok"], true);
  EXPECT_EQ(server->stats().closed_too_many, 1u);
}

TEST_F(ControlServerTest, HandlerFailuresBecomeErrorRepliesAndTheConnectionLives) {
  handler.throw_on = ControlCommand::kTelemetry;
  handler.two_lines_on = ControlCommand::kPing;
  start();
  RawClient c(options.path);
  ASSERT_TRUE(c.send("telemetry\nping\nstatus\n"));
  EXPECT_EQ(json::parse(c.readLine().value())["error"], "internal error: handler exploded");
  EXPECT_EQ(json::parse(c.readLine().value())["error"],
            "internal error: the reply to \"ping\" spans more than one line");
  EXPECT_EQ(json::parse(c.readLine().value())["command"], "status");
  EXPECT_EQ(server->stats().errors, 2u);
}

TEST_F(ControlServerTest, TheSocketFileHasTheConfiguredModeAndGroup) {
  const group* users = ::getgrnam("users");
  if (users == nullptr) GTEST_SKIP() << "no group \"users\" on this system";
  const gid_t gid = users->gr_gid;
  options.group = "users";
  options.mode = 0660;
  start();
  struct stat st {};
  ASSERT_EQ(::stat(options.path.c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 07777, 0660u);
  EXPECT_EQ(st.st_gid, gid);
}

TEST_F(ControlServerTest, AnUnknownGroupIsNamedAndNothingIsCreated) {
  options.group = "no-such-group-walker";
  ControlServer s(options, handler);
  EXPECT_EQ(s.start(),
            "control socket " + options.path + ": group \"no-such-group-walker\": no such group");
  EXPECT_NE(::access(options.path.c_str(), F_OK), 0);
}

TEST_F(ControlServerTest, AStaleSocketIsReplacedALiveOneAndAFileAreNot) {
  // A dead daemon's socket: bound, never unlinked.
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  options.path.copy(address.sun_path, sizeof address.sun_path - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address), 0);
  ::close(fd);
  start();
  EXPECT_EQ(ask("ping")["ok"], true);

  ControlServer second(options, handler);
  EXPECT_EQ(second.start(),
            options.path + " is held by test_control_se (pid " + std::to_string(::getpid()) + ")");
  EXPECT_EQ(ask("ping")["ok"], true) << "the live socket was not removed";

  server.reset();
  std::ofstream(options.path) << "not a socket";
  ControlServer third(options, handler);
  EXPECT_EQ(third.start(), options.path + ": exists and is not a socket; not removing it");
  EXPECT_EQ(::access(options.path.c_str(), F_OK), 0);
}

TEST_F(ControlServerTest, StopRemovesTheSocketIsIdempotentAndTheServerRestarts) {
  start();
  server->stop();
  EXPECT_NE(::access(options.path.c_str(), F_OK), 0);
  server->stop();
  std::string error;
  EXPECT_FALSE(requestDaemon(options.path, "ping", error));
  EXPECT_EQ(error, "walkerd is not running (no control socket at " + options.path + ")");
  ASSERT_EQ(server->start(), "");
  EXPECT_EQ(ask("ping")["ok"], true);
}

TEST_F(ControlServerTest, TheClientSaysWhenNobodyListens) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  options.path.copy(address.sun_path, sizeof address.sun_path - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address), 0);
  std::string error;
  EXPECT_FALSE(requestDaemon(options.path, "ping", error));
  EXPECT_EQ(error, "walkerd is not running (nothing listens on the control socket at " +
                       options.path + ")");
  ::close(fd);
  EXPECT_FALSE(requestDaemon(options.path, "two\nlines", error));
  EXPECT_EQ(error, "a request is one line: it must not contain a newline");
}

// --- Peer credentials: forked children connect with other uids and groups --------------------

/// The parent's side of a forked child that writes to the pipe `out`: everything it wrote, once
/// it has ended (and been reaped).
std::string outputOf(pid_t child, int out[2]) {
  ::close(out[1]);
  std::string text;
  char buf[4096];
  ssize_t n = 0;
  while ((n = ::read(out[0], buf, sizeof buf)) > 0)
    text.append(buf, static_cast<std::size_t>(n));
  ::close(out[0]);
  ::waitpid(child, nullptr, 0);
  return text;
}

/// Writes `request`'s reply line (with its newline) to `out`, or "ERROR <what>\n": system calls
/// and stack buffers only. The child of a multi-threaded process (the server's thread runs in
/// this one) may not allocate: a lock another thread held at fork() stays held in the child for
/// ever — with AddressSanitizer's allocator that hung this test.
void askRaw(const char* path, const std::string& request, int out) {
  auto fail = [out](const char* what) {
    const char prefix[] = "ERROR ";
    [[maybe_unused]] ssize_t n = ::write(out, prefix, sizeof prefix - 1);
    n = ::write(out, what, std::strlen(what));
    n = ::write(out, "\n", 1);
  };
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  if (fd < 0) return fail("socket");
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path, sizeof addr.sun_path - 1);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return fail("connect");
  }
  if (::write(fd, request.data(), request.size()) != static_cast<ssize_t>(request.size()) ||
      ::write(fd, "\n", 1) != 1) {
    ::close(fd);
    return fail("write");
  }
  char line[8192];
  std::size_t have = 0;
  while (have < sizeof line) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 10000) <= 0) break;
    const ssize_t n = ::read(fd, line + have, sizeof line - have);
    if (n <= 0) break;
    have += static_cast<std::size_t>(n);
    if (std::memchr(line, '\n', have) != nullptr) break;
  }
  ::close(fd);
  const void* end = std::memchr(line, '\n', have);
  if (end == nullptr) return fail("no reply line");
  [[maybe_unused]] const ssize_t n =
      ::write(out, line, static_cast<std::size_t>(static_cast<const char*>(end) - line) + 1);
}

/// In a forked child with the given credentials, asks each of `requests` and returns the
/// replies (or "ERROR <what>" for a request that got none), one per request.
std::vector<std::string> askAs(uid_t uid, gid_t gid, const std::vector<gid_t>& groups,
                               const std::string& path, const std::vector<std::string>& requests,
                               pid_t* child_pid = nullptr) {
  int out[2];
  if (::pipe(out) != 0) return {};
  const pid_t child = ::fork();
  if (child == 0) {
    ::close(out[0]);
    // Groups and gid first: once the uid is not 0, they cannot be changed any more.
    if (::setgroups(groups.size(), groups.data()) != 0 || ::setegid(gid) != 0 ||
        ::seteuid(uid) != 0) {
      const char failed[] = "SETUP failed\n";
      [[maybe_unused]] const ssize_t n = ::write(out[1], failed, sizeof failed - 1);
    } else {
      for (const auto& r : requests)
        askRaw(path.c_str(), r, out[1]);
    }
    ::_exit(0);
  }
  if (child_pid != nullptr) *child_pid = child;
  const std::string text = outputOf(child, out);
  std::vector<std::string> lines;
  for (std::size_t start = 0, end; (end = text.find('\n', start)) != std::string::npos;
       start = end + 1)
    lines.push_back(text.substr(start, end - start));
  return lines;
}

/// walkerctl's own client (requestDaemon) as `uid`: a forked child sets its credentials and
/// execs `EXE --socket PATH REQUEST` (EXE: a ReachableCopy of walkerctl) — exec, not the client
/// in the child itself, for the reason askRaw() gives. Returns walkerctl's first line of output
/// (stdout and stderr; in a sanitizer build LeakSanitizer adds lines of its own: it cannot run
/// with the effective uid changed).
std::string walkerctlAs(const std::string& exe, uid_t uid, gid_t gid, const std::string& path,
                        const std::string& request) {
  std::vector<std::string> args = {exe, "--socket", path, request};
  std::vector<char*> argv;
  for (auto& a : args)
    argv.push_back(a.data());
  argv.push_back(nullptr);
  int out[2];
  if (::pipe(out) != 0) return "pipe failed";
  const pid_t child = ::fork();
  if (child == 0) {
    ::close(out[0]);
    ::dup2(out[1], STDOUT_FILENO);
    ::dup2(out[1], STDERR_FILENO);
    if (::setgroups(0, nullptr) == 0 && ::setegid(gid) == 0 && ::seteuid(uid) == 0)
      ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  const std::string text = outputOf(child, out);
  return text.substr(0, text.find('\n') + 1);
}

constexpr uid_t kNobody = 65534;
constexpr gid_t kNogroup = 65534;

class PeerCredentialTest : public ControlServerTest {
 protected:
  void SetUp() override {
    if (::geteuid() != 0) GTEST_SKIP() << "needs root to connect as other users";
    const group* users = ::getgrnam("users");
    if (users == nullptr) GTEST_SKIP() << "no group \"users\" on this system";
    control_gid = users->gr_gid;
    ControlServerTest::SetUp();
    ASSERT_EQ(::chmod(dir.c_str(), 0755), 0);  // reachable by the children's uids
    options.group = "users";
    options.mode = 0666;  // everybody may connect: the credential check is what decides
  }
  gid_t control_gid = 0;
};

TEST_F(PeerCredentialTest, ANonMemberMayReadAndStopButNotMoveAndIsLogged) {
  start();
  const std::vector<std::string> requests = {"status",      "ping",   "telemetry",
                                             "mode stop",   "disarm", "mode track",
                                             "mode active", "arm",    "reset-fault"};
  pid_t child = 0;
  const auto replies = askAs(kNobody, kNogroup, {}, options.path, requests, &child);
  ASSERT_EQ(replies.size(), requests.size()) << (replies.empty() ? "" : replies[0]);
  for (std::size_t i = 0; i < 5; ++i) {
    const json r = json::parse(replies[i]);
    EXPECT_EQ(r["ok"], true) << requests[i];
    EXPECT_EQ(r["may_move"], false) << "the handler is told who asked";
    EXPECT_EQ(r["uid"], kNobody);
  }
  for (std::size_t i = 5; i < requests.size(); ++i) {
    const json r = json::parse(replies[i]);
    EXPECT_EQ(r["ok"], false) << requests[i];
    EXPECT_FALSE(r.contains("malformed"));
    EXPECT_EQ(r["error"], "permission denied: \"" + requests[i] +
                              "\" moves the walker and needs root or walkerd's user (uid 0) or "
                              "a member of group \"users\"; uid 65534 (pid " +
                              std::to_string(child) + ") is none of these");
  }
  EXPECT_EQ(server->stats().refused_permission, 4u);
  EXPECT_EQ(handler.calls, 5) << "refused requests never reach the handler";
  EXPECT_TRUE(logged("refused \"arm\" from pid " + std::to_string(child) + " (uid 65534"));
}

TEST_F(PeerCredentialTest, ASupplementaryMemberOfTheControlGroupMayMove) {
  start();
  const auto replies = askAs(kNobody, kNogroup, {control_gid}, options.path, {"arm"});
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(json::parse(replies[0])["ok"], true) << replies[0];
  EXPECT_EQ(json::parse(replies[0])["may_move"], true);
  EXPECT_EQ(server->stats().refused_permission, 0u);
}

TEST_F(PeerCredentialTest, APrimaryMemberOfTheControlGroupMayMove) {
  start();
  const auto replies = askAs(kNobody, control_gid, {}, options.path, {"mode track"});
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_EQ(json::parse(replies[0])["ok"], true) << replies[0];
}

TEST_F(PeerCredentialTest, WithoutAControlGroupOnlyRootAndTheDaemonsUserMayMove) {
  options.group.clear();
  start();
  const auto replies = askAs(kNobody, kNogroup, {control_gid}, options.path, {"arm"});
  ASSERT_EQ(replies.size(), 1u);
  EXPECT_NE(json::parse(replies[0])["error"].get<std::string>().find(
                "\"arm\" moves the walker and needs root or walkerd's user (uid 0); uid 65534"),
            std::string::npos)
      << replies[0];
  EXPECT_EQ(ask("arm")["ok"], true) << "root may";
}

TEST_F(PeerCredentialTest, TheDaemonsOwnUserMayMoveAnotherUserMayNot) {
  // The server runs in a child as uid 65534 (not root, not in the group); the same child then
  // asks as 65534 (its own user) and as 65533.
  ASSERT_EQ(::chown(dir.c_str(), kNobody, kNogroup), 0);
  options.group.clear();  // uid 65534 may not give the socket a group it is not in
  int out[2];
  ASSERT_EQ(::pipe(out), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(out[0]);
    std::string text;
    if (::setgroups(0, nullptr) != 0 || ::setegid(kNogroup) != 0 || ::seteuid(kNobody) != 0) {
      text = "SETUP failed\n";
    } else {
      TestHandler h;
      ControlServer s(options, h);
      const std::string started = s.start();
      std::string error;
      const auto own = requestDaemon(options.path, "arm", error, 10000);
      text += started + "|" + own.value_or("ERROR " + error) + "\n";
      // The saved uid is still 0: back to root, then to another user.
      if (::seteuid(0) != 0 || ::seteuid(kNobody - 1) != 0) _exit(3);
      const auto other = requestDaemon(options.path, "arm", error, 10000);
      text += other.value_or("ERROR " + error) + "\n";
      [[maybe_unused]] const int back = ::seteuid(0);
      s.stop();
    }
    [[maybe_unused]] const ssize_t n = ::write(out[1], text.data(), text.size());
    ::_exit(0);
  }
  const std::string text = outputOf(child, out);
  const auto bar = text.find('|');
  const auto newline = text.find('\n');
  ASSERT_NE(bar, std::string::npos) << text;
  ASSERT_NE(newline, std::string::npos) << text;
  EXPECT_EQ(text.substr(0, bar), "") << "start() as uid 65534";
  EXPECT_EQ(json::parse(text.substr(bar + 1, newline - bar - 1))["ok"], true) << text;
  const json other = json::parse(text.substr(newline + 1));
  EXPECT_EQ(other["ok"], false);
  EXPECT_NE(other["error"].get<std::string>().find("walkerd's user (uid 65534)"), std::string::npos)
      << other.dump();
}

TEST_F(PeerCredentialTest, TheClientExplainsAPermissionDeniedConnect) {
  options.group.clear();
  options.mode = 0660;  // root:root 0660: uid 65534 may not even connect
  // uid 65534 execs a copy: the build tree may be closed to it (a checkout under /root).
  const test::ReachableCopy walkerctl(std::string(WALKER_BINARY_DIR) + "/bin/walkerctl");
  if (walkerctl.path().empty()) GTEST_SKIP() << walkerctl.error();
  start();
  EXPECT_EQ(walkerctlAs(walkerctl.path(), kNobody, kNogroup, options.path, "status"),
            "walkerctl: permission denied on the control socket " + options.path +
                " (owner root, group root, mode 0660): run as root or as a member of group "
                "root\n");
  ASSERT_EQ(::chmod(dir.c_str(), 0700), 0);
  EXPECT_EQ(walkerctlAs(walkerctl.path(), kNobody, kNogroup, options.path, "status"),
            "walkerctl: permission denied on the control socket " + options.path +
                " (its directory is closed to this user: run as root or as walkerd's group)\n");
  EXPECT_EQ(server->stats().accepted, 0u);
}

}  // namespace
}  // namespace walker::app
