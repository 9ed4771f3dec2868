#include "walker/hal/terminal_screen.hpp"

#include <langinfo.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <clocale>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <ctime>

#include "walker/util/text_columns.hpp"

namespace walker::hal {

namespace {

constexpr char kEnter[] = "\x1b[?1049h\x1b[?25l\x1b[H\x1b[2J";  // alternate screen, no cursor
constexpr char kLeave[] = "\x1b[?25h\x1b[?1049l";  // cursor back, the screen of before back
constexpr char kKeyCtrlC = 0x03, kKeyCtrlL = 0x0c, kKeyCtrlZ = 0x1a;

// What the handlers saw; wait() takes them. Signals are the process's, hence file scope.
volatile std::sig_atomic_t g_quit = 0, g_redraw = 0, g_suspend = 0;

extern "C" void onSignal(int sig) {
  if (sig == SIGWINCH || sig == SIGCONT)
    g_redraw = 1;
  else if (sig == SIGTSTP)
    g_suspend = 1;
  else
    g_quit = 1;
}

constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGWINCH, SIGTSTP, SIGCONT};
constexpr std::size_t kSignalCount = sizeof kSignals / sizeof kSignals[0];
struct sigaction g_old_actions[kSignalCount];
sigset_t g_old_mask;

sigset_t ourSignals() noexcept {
  sigset_t set;
  sigemptyset(&set);
  for (const int s : kSignals)
    sigaddset(&set, s);
  return set;
}

/// All of it, or as much as the terminal takes (a terminal that went away takes nothing).
void writeAll(int fd, const char* data, std::size_t size) noexcept {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

std::int64_t nowMs() noexcept {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1000 + t.tv_nsec / 1000000;
}

}  // namespace

std::string screenFrame(const std::vector<std::string>& lines, TerminalSize size) {
  std::string out = "\x1b[H";
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (i > 0) out += "\r\n";
    out += lines[i];
    if (util::displayColumns(lines[i]) < static_cast<std::size_t>(size.columns)) out += "\x1b[K";
  }
  if (lines.empty())
    out += "\x1b[J";
  else if (lines.size() < static_cast<std::size_t>(size.rows))
    out += "\r\n\x1b[J";
  return out;
}

bool isTerminal(int fd) noexcept {
  return ::isatty(fd) == 1;
}

bool utf8Locale() noexcept {
  const char* current = std::setlocale(LC_CTYPE, nullptr);
  const std::string saved = current != nullptr ? current : "C";
  if (std::setlocale(LC_CTYPE, "") == nullptr) return false;  // the user's locale is not installed
  const char* codeset = nl_langinfo(CODESET);
  const bool utf8 = codeset != nullptr && (std::strcmp(codeset, "UTF-8") == 0);
  std::setlocale(LC_CTYPE, saved.c_str());
  return utf8;
}

TerminalScreen::TerminalScreen(int in_fd, int out_fd) : in_fd_(in_fd), out_fd_(out_fd) {
  keys_ = isTerminal(in_fd) && tcgetattr(in_fd, &saved_) == 0;  // after saved_'s initialiser
  g_quit = 0;
  g_redraw = 0;
  g_suspend = 0;
  // Blocked but for ppoll() in wait(): a signal can never slip in between a check and the wait.
  const sigset_t ours = ourSignals();
  sigprocmask(SIG_BLOCK, &ours, &g_old_mask);
  struct sigaction a {};
  a.sa_handler = onSignal;
  sigemptyset(&a.sa_mask);
  for (std::size_t i = 0; i < kSignalCount; ++i)
    sigaction(kSignals[i], &a, &g_old_actions[i]);
  enter();
}

TerminalScreen::~TerminalScreen() {
  leave();
  for (std::size_t i = 0; i < kSignalCount; ++i)
    sigaction(kSignals[i], &g_old_actions[i], nullptr);
  sigprocmask(SIG_SETMASK, &g_old_mask, nullptr);
}

void TerminalScreen::enter() noexcept {
  if (keys_) {
    termios raw = saved_;
    raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO | ISIG | IEXTEN);
    raw.c_iflag &= ~static_cast<tcflag_t>(IXON | ICRNL);
    raw.c_cc[VMIN] = 1;
    raw.c_cc[VTIME] = 0;
    tcsetattr(in_fd_, TCSANOW, &raw);
  }
  writeAll(out_fd_, kEnter, sizeof kEnter - 1);
}

void TerminalScreen::leave() noexcept {
  writeAll(out_fd_, kLeave, sizeof kLeave - 1);
  if (keys_) tcsetattr(in_fd_, TCSANOW, &saved_);
}

void TerminalScreen::suspend() noexcept {
  leave();
  // Stopped with the default action, the terminal as the shell expects it; continued, ours again.
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  sigemptyset(&dfl.sa_mask);
  struct sigaction mine {};
  sigaction(SIGTSTP, &dfl, &mine);
  sigset_t tstp;
  sigemptyset(&tstp);
  sigaddset(&tstp, SIGTSTP);
  sigprocmask(SIG_UNBLOCK, &tstp, nullptr);
  raise(SIGTSTP);
  sigprocmask(SIG_BLOCK, &tstp, nullptr);
  sigaction(SIGTSTP, &mine, nullptr);
  enter();
}

TerminalSize TerminalScreen::size() const noexcept {
  winsize w{};
  if (ioctl(out_fd_, TIOCGWINSZ, &w) != 0 || w.ws_col == 0 || w.ws_row == 0) return {};
  return {w.ws_col, w.ws_row};
}

void TerminalScreen::draw(const std::vector<std::string>& lines) {
  const std::string frame = screenFrame(lines, size());
  writeAll(out_fd_, frame.data(), frame.size());
}

ScreenEvent TerminalScreen::wait(int timeout_ms) {
  const std::int64_t deadline = nowMs() + timeout_ms;
  for (;;) {
    if (g_quit != 0) {
      g_quit = 0;
      return ScreenEvent::kQuit;
    }
    if (g_suspend != 0) {
      g_suspend = 0;
      suspend();
      return ScreenEvent::kRedraw;
    }
    if (g_redraw != 0) {
      g_redraw = 0;
      if (keys_) enter();  // after SIGCONT the shell may have reset the terminal's modes
      return ScreenEvent::kRedraw;
    }
    const std::int64_t left = deadline - nowMs();
    if (left <= 0) return ScreenEvent::kTimeout;
    pollfd p{in_fd_, POLLIN, 0};
    const timespec t{static_cast<time_t>(left / 1000), static_cast<long>(left % 1000) * 1000000L};
    const int n = ppoll(&p, keys_ ? 1 : 0, &t, &g_old_mask);
    if (n <= 0) continue;  // a signal (the flags say which), or the time is up
    if ((p.revents & POLLIN) == 0) return ScreenEvent::kQuit;  // the terminal hung up
    char keys[64];
    const ssize_t got = ::read(in_fd_, keys, sizeof keys);
    if (got == 0) return ScreenEvent::kQuit;
    for (ssize_t i = 0; i < got; ++i) {
      const char k = keys[i];
      if (k == 'q' || k == 'Q' || k == kKeyCtrlC) return ScreenEvent::kQuit;
      if (k == kKeyCtrlZ) g_suspend = 1;
      if (k == kKeyCtrlL) g_redraw = 1;
    }
  }
}

}  // namespace walker::hal
