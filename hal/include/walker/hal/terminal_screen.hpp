#pragma once
// A terminal taken over for a full-screen view that redraws in place (walkerctl monitor), with
// plain ANSI/VT100 sequences every terminal emulator and the Linux console understand — no
// curses: the view is one fixed layout redrawn whole, so what curses adds (terminfo, windows,
// damage tracking) buys nothing here and would be one more dependency.
//
// While a TerminalScreen lives: the alternate screen (what was on the terminal comes back
// afterwards), the cursor hidden, and — when the input is a terminal — no echo, no line editing
// and no signal keys, so q, Ctrl-C and Ctrl-Z arrive as keys. SIGINT, SIGTERM and SIGHUP end
// the view (wait() answers kQuit) instead of killing the process with the terminal left raw;
// SIGWINCH asks for a redraw. Everything is put back by the destructor: the terminal's modes,
// the screen, the cursor, the signal handlers. Only one may live at a time (the signals are the
// process's).
#include <string>
#include <vector>

#include <termios.h>

namespace walker::hal {

struct TerminalSize {
  int columns = 80;
  int rows = 24;
};

/// The bytes that draw `lines` from the top-left corner over the whole screen of `size`: each
/// line, the rest of its row cleared (except on a line that fills the row: clearing there would
/// erase its last character on terminals that keep the cursor on the last column), rows joined
/// by CR LF, nothing written after the last row (a line feed there would scroll) but the rows
/// below it cleared when the screen has more. `lines` must already fit (at most size.rows
/// lines of at most size.columns columns; app::fitMonitor does that).
std::string screenFrame(const std::vector<std::string>& lines, TerminalSize size);

/// isatty().
bool isTerminal(int fd) noexcept;
/// Whether the user's locale (LC_ALL / LC_CTYPE / LANG) encodes characters in UTF-8.
bool utf8Locale() noexcept;

enum class ScreenEvent {
  kTimeout,  // nothing happened
  kQuit,     // q, Q, Ctrl-C, or SIGINT / SIGTERM / SIGHUP
  kRedraw,   // the terminal changed size, or the view came back after Ctrl-Z
};

class TerminalScreen {
 public:
  /// Takes over the terminal on `out_fd` (and `in_fd` for keys when it is a terminal).
  TerminalScreen(int in_fd, int out_fd);
  ~TerminalScreen();
  TerminalScreen(const TerminalScreen&) = delete;
  TerminalScreen& operator=(const TerminalScreen&) = delete;

  /// The terminal's size now (80 × 24 when it does not say).
  TerminalSize size() const noexcept;
  /// Writes screenFrame(lines, size()).
  void draw(const std::vector<std::string>& lines);
  /// Waits up to `timeout_ms` for a key or a signal. Ctrl-Z suspends the process with the
  /// terminal given back, and takes it over again when the shell continues it (kRedraw).
  ScreenEvent wait(int timeout_ms);

 private:
  void enter() noexcept;
  void leave() noexcept;
  void suspend() noexcept;

  int in_fd_, out_fd_;
  bool keys_ = false;  // in_fd_ is a terminal
  termios saved_{};
};

}  // namespace walker::hal
