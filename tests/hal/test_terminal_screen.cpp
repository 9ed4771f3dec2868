// hal/terminal_screen.hpp on a real pseudo-terminal: what it writes, the modes it sets and puts
// back, the keys and signals that end or redraw the view, the size it reads; screenFrame()'s bytes.
#include "walker/hal/terminal_screen.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <string>

namespace walker::hal {
namespace {

/// A pty pair: the test plays the terminal emulator on the master.
struct Pty {
  Pty() {
    master = posix_openpt(O_RDWR | O_NOCTTY);
    EXPECT_GE(master, 0);
    EXPECT_EQ(grantpt(master), 0);
    EXPECT_EQ(unlockpt(master), 0);
    slave = ::open(ptsname(master), O_RDWR | O_NOCTTY);
    EXPECT_GE(slave, 0);
    // The bytes as written (no NL → CR NL on the way out): the test compares them.
    termios t{};
    EXPECT_EQ(tcgetattr(slave, &t), 0);
    t.c_oflag &= ~static_cast<tcflag_t>(OPOST);
    EXPECT_EQ(tcsetattr(slave, TCSANOW, &t), 0);
  }
  ~Pty() {
    ::close(slave);
    ::close(master);
  }
  /// What the program wrote so far.
  std::string output() const {
    std::string out;
    pollfd p{master, POLLIN, 0};
    while (poll(&p, 1, 50) > 0) {
      char buf[4096];
      const ssize_t n = ::read(master, buf, sizeof buf);
      if (n <= 0) break;
      out.append(buf, static_cast<std::size_t>(n));
    }
    return out;
  }
  void type(const std::string& keys) const {
    ASSERT_EQ(::write(master, keys.data(), keys.size()), static_cast<ssize_t>(keys.size()));
  }
  int master = -1, slave = -1;
};

TEST(ScreenFrame, EachRowIsClearedToItsEndAndTheRowsBelowTheLastToo) {
  EXPECT_EQ(screenFrame({"ab", "c"}, {10, 5}), "\x1b[Hab\x1b[K\r\nc\x1b[K\r\n\x1b[J");
}

TEST(ScreenFrame, ARowThatFillsTheWidthIsNotClearedAndTheLastRowGetsNoLineFeed) {
  // 3 columns: "abc" fills its row (clearing would erase the c on many terminals); "é→" is two
  // columns of five bytes; the screen has no row below the last, so nothing follows it.
  EXPECT_EQ(screenFrame({"abc", "\xc3\xa9\xe2\x86\x92"}, {3, 2}),
            "\x1b[Habc\r\n\xc3\xa9\xe2\x86\x92\x1b[K");
  EXPECT_EQ(screenFrame({}, {3, 2}), "\x1b[H\x1b[J");
}

TEST(TerminalScreen, TakesOverTheTerminalAndGivesItBackAsItWas) {
  Pty t;
  termios before{};
  ASSERT_EQ(tcgetattr(t.slave, &before), 0);
  ASSERT_NE(before.c_lflag & ICANON, 0u);
  {
    TerminalScreen screen(t.slave, t.slave);
    termios during{};
    ASSERT_EQ(tcgetattr(t.slave, &during), 0);
    EXPECT_EQ(during.c_lflag & (ICANON | ECHO | ISIG), 0u);
    EXPECT_EQ(t.output(), "\x1b[?1049h\x1b[?25l\x1b[H\x1b[2J");
    screen.draw({"hello"});
    EXPECT_EQ(t.output(), "\x1b[Hhello\x1b[K\r\n\x1b[J");
  }
  EXPECT_EQ(t.output(), "\x1b[?25h\x1b[?1049l");
  termios after{};
  ASSERT_EQ(tcgetattr(t.slave, &after), 0);
  EXPECT_EQ(after.c_lflag, before.c_lflag);
  EXPECT_EQ(after.c_iflag, before.c_iflag);
  EXPECT_EQ(after.c_cc[VMIN], before.c_cc[VMIN]);
}

TEST(TerminalScreen, QAndCtrlCQuitOtherKeysDoNot) {
  Pty t;
  TerminalScreen screen(t.slave, t.slave);
  EXPECT_EQ(screen.wait(10), ScreenEvent::kTimeout);
  t.type("x");
  EXPECT_EQ(screen.wait(10), ScreenEvent::kTimeout);
  t.type("q");
  EXPECT_EQ(screen.wait(5000), ScreenEvent::kQuit);
  t.type("\x03");  // Ctrl-C arrives as a key: ISIG is off
  EXPECT_EQ(screen.wait(5000), ScreenEvent::kQuit);
  t.type("\x0c");  // Ctrl-L redraws
  EXPECT_EQ(screen.wait(5000), ScreenEvent::kRedraw);
}

TEST(TerminalScreen, SignalsEndTheViewOrRedrawItAndTheirHandlersArePutBack) {
  Pty t;
  struct sigaction before {};
  sigaction(SIGTERM, nullptr, &before);
  {
    TerminalScreen screen(t.slave, t.slave);
    raise(SIGTERM);  // blocked until wait(): it must not kill the test
    EXPECT_EQ(screen.wait(5000), ScreenEvent::kQuit);
    raise(SIGINT);
    EXPECT_EQ(screen.wait(5000), ScreenEvent::kQuit);
    raise(SIGWINCH);
    EXPECT_EQ(screen.wait(5000), ScreenEvent::kRedraw);
  }
  struct sigaction after {};
  sigaction(SIGTERM, nullptr, &after);
  EXPECT_EQ(after.sa_handler, before.sa_handler);
  sigset_t mask;
  sigprocmask(SIG_SETMASK, nullptr, &mask);
  EXPECT_EQ(sigismember(&mask, SIGTERM), 0);
}

TEST(TerminalScreen, ReadsTheTerminalsSize) {
  Pty t;
  winsize w{};
  w.ws_col = 60;
  w.ws_row = 20;
  ASSERT_EQ(ioctl(t.slave, TIOCSWINSZ, &w), 0);
  TerminalScreen screen(t.slave, t.slave);
  EXPECT_EQ(screen.size().columns, 60);
  EXPECT_EQ(screen.size().rows, 20);
}

TEST(TerminalScreen, WithoutATerminalForKeysItStillEndsOnASignal) {
  Pty t;
  int pipe_fds[2];
  ASSERT_EQ(pipe(pipe_fds), 0);
  {
    TerminalScreen screen(pipe_fds[0], t.slave);  // keys from a pipe: never read
    ASSERT_EQ(::write(pipe_fds[1], "q", 1), 1);
    EXPECT_EQ(screen.wait(10), ScreenEvent::kTimeout);
    raise(SIGHUP);
    EXPECT_EQ(screen.wait(5000), ScreenEvent::kQuit);
  }
  ::close(pipe_fds[0]);
  ::close(pipe_fds[1]);
}

TEST(Utf8Locale, FollowsTheEnvironmentAndLeavesTheProcessLocaleAlone) {
  const char* old = std::getenv("LC_ALL");
  const std::string saved = old != nullptr ? old : "";
  setenv("LC_ALL", "C", 1);
  EXPECT_FALSE(utf8Locale());
  setenv("LC_ALL", "C.UTF-8", 1);
  EXPECT_TRUE(utf8Locale());
  EXPECT_STREQ(std::setlocale(LC_CTYPE, nullptr), "C");
  if (old != nullptr)
    setenv("LC_ALL", saved.c_str(), 1);
  else
    unsetenv("LC_ALL");
}

}  // namespace
}  // namespace walker::hal
