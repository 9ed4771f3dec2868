// walkersim's pseudo-terminals as a USB serial adapter would be: given to a group with mode 0660,
// and a client's exclusive flag (TIOCEXCL) gone with the client — killed, crashed or closed — so
// that the next client, whoever it runs as, opens it again (issue 20: under walkerd.service a
// restarted walkerd could never reconnect). Real ptys, real users: the checks that need another
// user run in a forked child that drops to "nobody", and skip without root.
#include "walker/hal/pseudo_terminal.hpp"

#include <fcntl.h>
#include <grp.h>
#include <gtest/gtest.h>
#include <pwd.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <string>

#include "walker/hal/serial_port.hpp"

namespace walker::hal {
namespace {

/// Whether the terminal at `path` has its exclusive flag set (TIOCGEXCL through a fresh
/// descriptor: root may open an exclusive terminal).
bool exclusive(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return errno == EBUSY;  // not root: refused because it is exclusive
  int flag = 0;
  ::ioctl(fd, TIOCGEXCL, &flag);
  ::close(fd);
  return flag != 0;
}

/// errno of an open of `path` by user "nobody" in a child (0: it opened).
int openAsNobody(const std::string& path) {
  const pid_t child = ::fork();
  if (child == 0) {
    const passwd* nobody = ::getpwnam("nobody");
    if (nobody == nullptr || ::setgroups(0, nullptr) != 0 || ::setgid(nobody->pw_gid) != 0 ||
        ::setuid(nobody->pw_uid) != 0)
      ::_exit(200);
    const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
    ::_exit(fd >= 0 ? 0 : errno);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// Probes `pty` as walkersim's ticks do, the clock advanced past each probe interval, until it
/// has cleared a flag or `probes` probes are done.
void probe(PseudoTerminal& pty, int probes) {
  static std::int64_t now = 0;
  for (int i = 0; i < probes && pty.exclusiveReleases() == 0; ++i) {
    now += PseudoTerminal::kProbeIntervalNs;
    pty.clearAbandonedExclusive(now);
  }
}

TEST(PseudoTerminal, SetAccessGivesTheSlaveToTheGroupWithTheMode) {
  PseudoTerminal pty;
  ASSERT_EQ(pty.open(), "");
  // Root may choose any group; another user one of its own (its primary group here).
  const group* dialout = ::getgrnam("dialout");
  const gid_t gid = ::geteuid() == 0 && dialout != nullptr ? dialout->gr_gid : ::getegid();
  ASSERT_EQ(pty.setAccess(gid, 0660), "");
  struct stat st {};
  ASSERT_EQ(::stat(pty.slavePath().c_str(), &st), 0);
  EXPECT_EQ(st.st_gid, gid);
  EXPECT_EQ(st.st_mode & 07777, 0660u);
}

TEST(PseudoTerminal, SetAccessToAGroupNotOursNamesTheCall) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to become nobody";
  PseudoTerminal pty;
  ASSERT_EQ(pty.open(), "");
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t child = ::fork();
  if (child == 0) {  // a pty of nobody's own, given to a group nobody is not in
    const passwd* nobody = ::getpwnam("nobody");
    if (nobody == nullptr || ::setgroups(0, nullptr) != 0 || ::setgid(nobody->pw_gid) != 0 ||
        ::setuid(nobody->pw_uid) != 0)
      ::_exit(1);
    PseudoTerminal own;
    std::string e = own.open();
    if (e.empty()) e = own.setAccess(0, 0660);
    (void)!::write(fds[1], e.data(), e.size());
    ::_exit(0);
  }
  ::close(fds[1]);
  char buf[256] = {};
  const ssize_t n = ::read(fds[0], buf, sizeof buf - 1);
  ::close(fds[0]);
  ::waitpid(child, nullptr, 0);
  const std::string e(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
  EXPECT_NE(e.find("fchown(/dev/pts/"), std::string::npos) << e;
  EXPECT_NE(e.find(", gid 0): Operation not permitted"), std::string::npos) << e;
}

TEST(PseudoTerminal, AKilledClientsExclusiveFlagIsClearedOnceItIsGone) {
  PseudoTerminal pty;
  ASSERT_EQ(pty.open(), "");
  // A client that sets TIOCEXCL (as walkerd's SerialPort does) and dies without giving it up.
  const pid_t child = ::fork();
  if (child == 0) {
    SerialPort port({pty.slavePath(), 921600, {}});
    if (!port.open().empty()) ::_exit(1);
    ::kill(::getpid(), SIGKILL);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << status;
  // The flag outlives the client: it belongs to the terminal, which our master keeps alive.
  EXPECT_TRUE(exclusive(pty.slavePath()));
  if (::geteuid() == 0) {
    ::chmod(pty.slavePath().c_str(), 0666);
    EXPECT_EQ(openAsNobody(pty.slavePath()), EBUSY);  // what a restarted walkerd got
  }
  // The first probe finds nobody left and clears it; later ones find nothing to do.
  probe(pty, 1);
  EXPECT_EQ(pty.exclusiveReleases(), 1u);
  probe(pty, 5);
  EXPECT_EQ(pty.exclusiveReleases(), 1u);
  EXPECT_EQ(pty.reopenFailures(), 0u);
  EXPECT_FALSE(exclusive(pty.slavePath()));
  if (::geteuid() == 0) {
    EXPECT_EQ(openAsNobody(pty.slavePath()), 0);
  }
}

TEST(PseudoTerminal, ALiveClientKeepsItsExclusiveFlag) {
  PseudoTerminal pty;
  ASSERT_EQ(pty.open(), "");
  SerialPort port({pty.slavePath(), 921600, {}});
  ASSERT_EQ(port.open(), "");
  // Probed again and again (another opener coming and going: root may open it), the holder is
  // still there and keeps its flag.
  for (int i = 0; i < 5; ++i) {
    EXPECT_TRUE(exclusive(pty.slavePath()));
    probe(pty, 1);
  }
  EXPECT_EQ(pty.exclusiveReleases(), 0u);
  EXPECT_TRUE(exclusive(pty.slavePath()));
  // Nothing of the probes reached the client: its bytes still flow both ways.
  const std::array<std::uint8_t, 3> hello{'h', 'i', '\n'};
  ASSERT_TRUE(pty.write(hello).ok());
  std::array<std::uint8_t, 8> got{};
  IoResult r;
  for (int i = 0; i < 1000 && !(r = port.read(got)).ok(); ++i)
    ::usleep(1000);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.bytes, 3u);
  if (::geteuid() == 0) {
    ::chmod(pty.slavePath().c_str(), 0666);
    EXPECT_EQ(openAsNobody(pty.slavePath()), EBUSY);  // the second reader stays refused
  }
}

}  // namespace
}  // namespace walker::hal
