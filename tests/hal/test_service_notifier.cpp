// ServiceNotifier against our own datagram sockets standing in for systemd's notify socket
// (systemd is not PID 1 here): the bytes of each message, the watchdog variables, and the
// failures a daemon must survive (peer gone, socket full, no socket).
#include "walker/hal/service_notifier.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "alloc_counter.hpp"
#include "child_process.hpp"

namespace walker::hal {
namespace {

// A bound AF_UNIX datagram socket playing systemd's part; reads never block.
class NotifyPeer {
 public:
  /// name: "/path" or "@abstract", as NOTIFY_SOCKET would carry it.
  explicit NotifyPeer(std::string name) : name_(std::move(name)) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    EXPECT_GE(fd_, 0) << std::strerror(errno);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::memcpy(address.sun_path, name_.data(), name_.size());
    auto length = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name_.size());
    if (name_.front() == '@') {
      address.sun_path[0] = '\0';
    } else {
      ++length;  // the path's NUL
    }
    const int bound = ::bind(fd_, reinterpret_cast<const sockaddr*>(&address), length);
    EXPECT_EQ(bound, 0) << name_ << ": " << std::strerror(errno);
  }
  ~NotifyPeer() { close(); }
  NotifyPeer(const NotifyPeer&) = delete;
  NotifyPeer& operator=(const NotifyPeer&) = delete;

  /// The next datagram, or nullopt when none is queued.
  std::optional<std::string> receive() const {
    std::array<char, 8192> buffer{};
    const ssize_t n = ::recv(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT);
    if (n < 0) return std::nullopt;
    return std::string(buffer.data(), static_cast<std::size_t>(n));
  }
  /// The pid the kernel attached to the next datagram (how NotifyAccess=main knows the sender).
  std::optional<pid_t> receiveSenderPid() const {
    std::array<char, 256> data{};
    iovec part{data.data(), data.size()};
    alignas(cmsghdr) std::array<char, CMSG_SPACE(sizeof(ucred))> control{};
    msghdr message{};
    message.msg_iov = &part;
    message.msg_iovlen = 1;
    message.msg_control = control.data();
    message.msg_controllen = control.size();
    if (::recvmsg(fd_, &message, MSG_DONTWAIT) < 0) return std::nullopt;
    for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_CREDENTIALS) {
        ucred credentials{};
        std::memcpy(&credentials, CMSG_DATA(c), sizeof(credentials));
        return credentials.pid;
      }
    }
    return std::nullopt;
  }
  void passCredentials() const {
    const int on = 1;
    ASSERT_EQ(::setsockopt(fd_, SOL_SOCKET, SO_PASSCRED, &on, sizeof(on)), 0);
  }
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  int fd_ = -1;
};

/// `first` followed by 'x' up to `length` bytes. (Not "/" + std::string(n, 'x'): GCC 12 raises a
/// false -Wrestrict alarm on it.)
std::string nameOfLength(char first, std::size_t length) {
  std::string name(length, 'x');
  name.front() = first;
  return name;
}

class ServiceNotifierTest : public ::testing::Test {
 protected:
  void SetUp() override {
    clearEnvironment();
    std::string pattern = ::testing::TempDir() + "walker_notify_XXXXXX";
    ASSERT_NE(::mkdtemp(pattern.data()), nullptr) << std::strerror(errno);
    dir_ = pattern;
  }
  void TearDown() override {
    clearEnvironment();
    ::unlink(socketPath().c_str());
    ::rmdir(dir_.c_str());
  }
  static void clearEnvironment() {
    ::unsetenv("NOTIFY_SOCKET");
    ::unsetenv("WATCHDOG_USEC");
    ::unsetenv("WATCHDOG_PID");
  }
  std::string socketPath() const { return dir_ + "/notify"; }
  /// An abstract name no other test process uses at the same time.
  static std::string abstractName() { return "@walkerd-test-notify-" + std::to_string(::getpid()); }

  std::string dir_;
};

TEST_F(ServiceNotifierTest, WithoutNotifySocketItIsDisabledAndSendsNothing) {
  ServiceNotifier notifier = ServiceNotifier::fromEnvironment();
  EXPECT_FALSE(notifier.enabled());
  EXPECT_FALSE(notifier.ready("TRACK"));
  EXPECT_FALSE(notifier.watchdog());
  EXPECT_FALSE(notifier.send("X=1"));
  EXPECT_EQ(notifier.sent(), 0U);
  EXPECT_EQ(notifier.failures(), 0U);
  EXPECT_EQ(notifier.watchdogIntervalNs(), 0);
  EXPECT_TRUE(notifier.problem().empty());
}

TEST_F(ServiceNotifierTest, PathSocketReceivesTheExactAssignments) {
  const NotifyPeer peer(socketPath());
  ::setenv("NOTIFY_SOCKET", peer.name().c_str(), 1);
  ServiceNotifier notifier = ServiceNotifier::fromEnvironment();
  ASSERT_TRUE(notifier.enabled()) << notifier.problem();
  EXPECT_EQ(notifier.socketName(), peer.name());

  EXPECT_TRUE(notifier.ready("TRACK 100 Hz, cycle p99 180 us"));
  EXPECT_EQ(peer.receive(), "READY=1\nSTATUS=TRACK 100 Hz, cycle p99 180 us");
  EXPECT_TRUE(notifier.ready());
  EXPECT_EQ(peer.receive(), "READY=1");
  EXPECT_TRUE(notifier.status("SAFE_STOP: IMU timeout"));
  EXPECT_EQ(peer.receive(), "STATUS=SAFE_STOP: IMU timeout");
  EXPECT_TRUE(notifier.watchdog());
  EXPECT_EQ(peer.receive(), "WATCHDOG=1");
  EXPECT_TRUE(notifier.reloading());
  EXPECT_EQ(peer.receive(), "RELOADING=1");
  EXPECT_TRUE(notifier.stopping());
  EXPECT_EQ(peer.receive(), "STOPPING=1");
  EXPECT_TRUE(notifier.send("STATUS=x\nERRNO=5"));
  EXPECT_EQ(peer.receive(), "STATUS=x\nERRNO=5");
  EXPECT_EQ(peer.receive(), std::nullopt);  // one datagram per message, nothing extra
  EXPECT_EQ(notifier.sent(), 7U);
  EXPECT_EQ(notifier.failures(), 0U);
}

TEST_F(ServiceNotifierTest, AbstractSocketReceivesTheExactAssignments) {
  const NotifyPeer peer(abstractName());
  ::setenv("NOTIFY_SOCKET", peer.name().c_str(), 1);
  ServiceNotifier notifier = ServiceNotifier::fromEnvironment();
  ASSERT_TRUE(notifier.enabled()) << notifier.problem();
  EXPECT_TRUE(notifier.ready("IDLE"));
  EXPECT_EQ(peer.receive(), "READY=1\nSTATUS=IDLE");
  EXPECT_TRUE(notifier.watchdog());
  EXPECT_EQ(peer.receive(), "WATCHDOG=1");
  EXPECT_EQ(notifier.sent(), 2U);
}

// systemd's own client (systemd-notify, a peer nobody here wrote) sends the same bytes for the
// same messages; --no-block skips its barrier round trip, which needs a real systemd.
TEST_F(ServiceNotifierTest, DatagramsAreByteForByteWhatSystemdNotifySends) {
  if (!test::onPath("systemd-notify")) GTEST_SKIP() << "systemd-notify not installed";
  const NotifyPeer peer(socketPath());
  ::setenv("NOTIFY_SOCKET", peer.name().c_str(), 1);
  ServiceNotifier notifier = ServiceNotifier::fromEnvironment();
  struct Case {
    std::vector<std::string> arguments;
    std::function<bool()> ours;
  };
  const std::vector<Case> cases = {
      {{"--ready", "--status=TRACK 100 Hz"}, [&] { return notifier.ready("TRACK 100 Hz"); }},
      {{"--ready"}, [&] { return notifier.ready(); }},
      {{"--status=SAFE_STOP: CAN timeout"},
       [&] { return notifier.status("SAFE_STOP: CAN timeout"); }},
      {{"WATCHDOG=1"}, [&] { return notifier.watchdog(); }},
      {{"RELOADING=1"}, [&] { return notifier.reloading(); }},
      {{"STOPPING=1"}, [&] { return notifier.stopping(); }},
  };
  for (const Case& c : cases) {
    std::vector<std::string> argv = {"systemd-notify", "--no-block"};
    argv.insert(argv.end(), c.arguments.begin(), c.arguments.end());
    test::ChildProcess reference(argv);
    ASSERT_TRUE(reference.started());
    ASSERT_EQ(reference.wait(30.0), 0) << argv.back();
    const auto expected = peer.receive();
    ASSERT_TRUE(expected.has_value()) << argv.back();
    ASSERT_TRUE(c.ours());
    EXPECT_EQ(peer.receive(), expected) << argv.back();
  }
}

TEST_F(ServiceNotifierTest, TheKernelAttachesOurPidForNotifyAccessMain) {
  const NotifyPeer peer(socketPath());
  peer.passCredentials();  // what systemd sets on its notify socket
  ::setenv("NOTIFY_SOCKET", peer.name().c_str(), 1);
  ServiceNotifier notifier = ServiceNotifier::fromEnvironment();
  ASSERT_TRUE(notifier.watchdog());
  EXPECT_EQ(peer.receiveSenderPid(), ::getpid());
}

TEST_F(ServiceNotifierTest, StatusIsTruncatedAtACharacterBoundary) {
  const NotifyPeer peer(socketPath());
  ::setenv("NOTIFY_SOCKET", peer.name().c_str(), 1);
  ServiceNotifier notifier = ServiceNotifier::fromEnvironment();
  const std::size_t max = ServiceNotifier::kMaxStatusBytes;

  EXPECT_TRUE(notifier.status(std::string(max, 'a')));
  EXPECT_EQ(peer.receive(), "STATUS=" + std::string(max, 'a'));  // exactly fits
  EXPECT_TRUE(notifier.status(std::string(max + 100, 'b')));
  EXPECT_EQ(peer.receive(), "STATUS=" + std::string(max, 'b'));
  // "é" is 0xC3 0xA9: at byte max-1 it would be cut in two, so it goes whole.
  EXPECT_TRUE(notifier.ready(std::string(max - 1, 'c') + "\xC3\xA9"));
  EXPECT_EQ(peer.receive(), "READY=1\nSTATUS=" + std::string(max - 1, 'c'));
  // A three-byte character "€" (E2 82 AC) starting at max-2: also dropped whole.
  EXPECT_TRUE(notifier.status(std::string(max - 2, 'd') + "\xE2\x82\xAC"));
  EXPECT_EQ(peer.receive(), "STATUS=" + std::string(max - 2, 'd'));
  // ... and kept when it fits.
  EXPECT_TRUE(notifier.status(std::string(max - 3, 'e') + "\xE2\x82\xAC"));
  EXPECT_EQ(peer.receive(), "STATUS=" + std::string(max - 3, 'e') + "\xE2\x82\xAC");
}

TEST_F(ServiceNotifierTest, StatusCannotInjectAssignments) {
  const NotifyPeer peer(socketPath());
  ::setenv("NOTIFY_SOCKET", peer.name().c_str(), 1);
  ServiceNotifier notifier = ServiceNotifier::fromEnvironment();
  EXPECT_TRUE(notifier.status("TRACK\nREADY=1\tx\r"));
  EXPECT_EQ(peer.receive(), "STATUS=TRACK READY=1 x ");
  EXPECT_TRUE(notifier.status(std::string("a\0b", 3)));
  EXPECT_EQ(peer.receive(), "STATUS=a b");
}

TEST_F(ServiceNotifierTest, WatchdogIntervalIsOursUnlessWatchdogPidNamesAnother) {
  ::setenv("WATCHDOG_USEC", "1500000", 1);
  EXPECT_EQ(ServiceNotifier::fromEnvironment().watchdogIntervalNs(), 1'500'000'000);

  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  EXPECT_EQ(ServiceNotifier::fromEnvironment().watchdogIntervalNs(), 1'500'000'000);

  // A child that inherited its parent's environment: not our watchdog, and nothing wrong.
  ::setenv("WATCHDOG_PID", std::to_string(::getppid()).c_str(), 1);
  const ServiceNotifier other = ServiceNotifier::fromEnvironment();
  EXPECT_EQ(other.watchdogIntervalNs(), 0);
  EXPECT_TRUE(other.problem().empty()) << other.problem();
}

TEST_F(ServiceNotifierTest, GarbageWatchdogVariablesMeanNoWatchdogAndSayWhy) {
  for (const char* usec : {"", "0", "-5", "5s", " 5", "1e6", "99999999999999999999",
                           "9223372036854776"}) {  // the last: > INT64_MAX ns
    ::setenv("WATCHDOG_USEC", usec, 1);
    const ServiceNotifier notifier = ServiceNotifier::fromEnvironment();
    EXPECT_EQ(notifier.watchdogIntervalNs(), 0) << "WATCHDOG_USEC=" << usec;
    EXPECT_NE(notifier.problem().find("WATCHDOG_USEC=\"" + std::string(usec) + "\""),
              std::string::npos)
        << notifier.problem();
  }
  ::setenv("WATCHDOG_USEC", "9223372036854775", 1);  // the largest that fits in ns
  EXPECT_EQ(ServiceNotifier::fromEnvironment().watchdogIntervalNs(), 9'223'372'036'854'775'000);

  ::setenv("WATCHDOG_USEC", "1000000", 1);
  for (const char* pid : {"", "abc", "0", "-1", "12x"}) {
    ::setenv("WATCHDOG_PID", pid, 1);
    const ServiceNotifier notifier = ServiceNotifier::fromEnvironment();
    EXPECT_EQ(notifier.watchdogIntervalNs(), 0) << "WATCHDOG_PID=" << pid;
    EXPECT_NE(notifier.problem().find("WATCHDOG_PID=\"" + std::string(pid) + "\""),
              std::string::npos)
        << notifier.problem();
  }
}

TEST_F(ServiceNotifierTest, UnusableNotifySocketIsDisabledAndSaysWhy) {
  for (const std::string& name :
       {std::string(), std::string("run/systemd/notify"), std::string("vsock:2:1234"),
        nameOfLength('/', 108), nameOfLength('@', 109)}) {
    ::setenv("NOTIFY_SOCKET", name.c_str(), 1);
    const ServiceNotifier notifier = ServiceNotifier::fromEnvironment();
    EXPECT_FALSE(notifier.enabled()) << name;
    EXPECT_NE(notifier.problem().find("NOTIFY_SOCKET=\"" + name + "\""), std::string::npos)
        << notifier.problem();
  }
  // The longest name that fits (107 bytes + NUL in a 108-byte sun_path).
  ::setenv("NOTIFY_SOCKET", nameOfLength('/', 107).c_str(), 1);
  EXPECT_TRUE(ServiceNotifier::fromEnvironment().enabled());
}

TEST_F(ServiceNotifierTest, APeerThatIsGoneFailsWithoutHarmAndIsReachedAgainWhenBack) {
  auto peer = std::make_unique<NotifyPeer>(socketPath());
  ::setenv("NOTIFY_SOCKET", peer->name().c_str(), 1);
  ServiceNotifier notifier = ServiceNotifier::fromEnvironment();
  ASSERT_TRUE(notifier.watchdog());

  peer->close();  // the socket file is left behind, nobody listens
  EXPECT_FALSE(notifier.watchdog());
  EXPECT_EQ(notifier.lastError(), ECONNREFUSED);
  ASSERT_EQ(::unlink(socketPath().c_str()), 0);  // and now the file is gone too
  EXPECT_FALSE(notifier.status("TRACK"));
  EXPECT_EQ(notifier.lastError(), ENOENT);
  EXPECT_EQ(notifier.failures(), 2U);

  // systemd re-executed and bound the same path again: no reopening needed.
  peer = std::make_unique<NotifyPeer>(socketPath());
  EXPECT_TRUE(notifier.watchdog());
  EXPECT_EQ(peer->receive(), "WATCHDOG=1");
  EXPECT_EQ(notifier.sent(), 2U);
}

TEST_F(ServiceNotifierTest, AnAbstractPeerThatIsGoneFailsWithoutHarm) {
  auto peer = std::make_unique<NotifyPeer>(abstractName());
  ::setenv("NOTIFY_SOCKET", peer->name().c_str(), 1);
  ServiceNotifier notifier = ServiceNotifier::fromEnvironment();
  peer.reset();
  EXPECT_FALSE(notifier.ready());
  EXPECT_EQ(notifier.lastError(), ECONNREFUSED);
  EXPECT_EQ(notifier.failures(), 1U);
}

TEST_F(ServiceNotifierTest, AFullSocketReturnsFalseInsteadOfBlocking) {
  const NotifyPeer peer(socketPath());
  ::setenv("NOTIFY_SOCKET", peer.name().c_str(), 1);
  ServiceNotifier notifier = ServiceNotifier::fromEnvironment();
  // Nobody reads: the peer's queue fills (net.unix.max_dgram_qlen datagrams, or its buffer).
  // A blocking send would hang here instead of returning false.
  constexpr int kLimit = 1'000'000;
  int accepted = 0;
  while (accepted < kLimit && notifier.watchdog())
    ++accepted;
  ASSERT_LT(accepted, kLimit) << "the socket never filled";
  EXPECT_GT(accepted, 0);
  EXPECT_EQ(notifier.lastError(), EAGAIN);
  EXPECT_EQ(notifier.failures(), 1U);
  EXPECT_FALSE(notifier.status("still full"));
  EXPECT_EQ(notifier.failures(), 2U);

  // systemd catches up: every queued datagram is intact and the next message goes through.
  int drained = 0;
  while (const auto message = peer.receive()) {
    EXPECT_EQ(*message, "WATCHDOG=1");
    ++drained;
  }
  EXPECT_EQ(drained, accepted);
  EXPECT_TRUE(notifier.ready("recovered"));
  EXPECT_EQ(peer.receive(), "READY=1\nSTATUS=recovered");
}

TEST_F(ServiceNotifierTest, SendRefusesEmptyAndOverlongDatagrams) {
  const NotifyPeer peer(socketPath());
  ::setenv("NOTIFY_SOCKET", peer.name().c_str(), 1);
  ServiceNotifier notifier = ServiceNotifier::fromEnvironment();
  EXPECT_FALSE(notifier.send(""));
  EXPECT_EQ(notifier.lastError(), EINVAL);
  const std::string longest = "STATUS=" + std::string(ServiceNotifier::kMaxDatagramBytes - 7, 'x');
  EXPECT_FALSE(notifier.send(longest + "x"));
  EXPECT_EQ(notifier.lastError(), EMSGSIZE);
  EXPECT_EQ(notifier.failures(), 2U);
  EXPECT_EQ(peer.receive(), std::nullopt);
  EXPECT_TRUE(notifier.send(longest));
  EXPECT_EQ(peer.receive(), longest);
}

TEST_F(ServiceNotifierTest, MovingHandsOverTheSocket) {
  const NotifyPeer peer(socketPath());
  ::setenv("NOTIFY_SOCKET", peer.name().c_str(), 1);
  ::setenv("WATCHDOG_USEC", "2000000", 1);
  ServiceNotifier first = ServiceNotifier::fromEnvironment();
  ASSERT_TRUE(first.watchdog());
  ServiceNotifier second(std::move(first));
  EXPECT_FALSE(first.enabled());   // NOLINT(bugprone-use-after-move): the moved-from state
  EXPECT_FALSE(first.watchdog());  // NOLINT(bugprone-use-after-move)
  EXPECT_TRUE(second.enabled());
  EXPECT_EQ(second.sent(), 1U);
  EXPECT_EQ(second.watchdogIntervalNs(), 2'000'000'000);
  ServiceNotifier third;
  third = std::move(second);
  EXPECT_TRUE(third.stopping());
  EXPECT_EQ(peer.receive(), "WATCHDOG=1");
  EXPECT_EQ(peer.receive(), "STOPPING=1");
  EXPECT_EQ(third.sent(), 2U);
}

TEST_F(ServiceNotifierTest, MessagesAllocateNothing) {
  const NotifyPeer peer(socketPath());
  ::setenv("NOTIFY_SOCKET", peer.name().c_str(), 1);
  ServiceNotifier notifier = ServiceNotifier::fromEnvironment();
  const std::string long_status(1000, 's');
  {
    const test::AllocationCounter counter;
    EXPECT_TRUE(notifier.ready("TRACK 100 Hz"));
    EXPECT_TRUE(notifier.status(long_status));
    EXPECT_TRUE(notifier.watchdog());
    EXPECT_TRUE(notifier.reloading());
    EXPECT_TRUE(notifier.stopping());
    EXPECT_TRUE(notifier.send("X=1"));
    EXPECT_FALSE(notifier.send(""));
    EXPECT_EQ(counter.count(), 0U);
  }
  EXPECT_EQ(notifier.sent(), 6U);
}

}  // namespace
}  // namespace walker::hal
