// walkerctl monitor (docs/daemon.md, "walkerctl monitor"): walkerd's status, polled.
//   on a terminal   one screen of 80 × 24 redrawn in place (app/monitor_screen.hpp), until q,
//                   Ctrl-C or SIGINT/SIGTERM/SIGHUP; the terminal given back as it was
//   otherwise       (a pipe, a file) plain successive reports, `--- HH:MM:SS` and the status as
//                   `walkerctl status` prints it: no escape codes in a log
//   --json          one reply per line, whatever the output
// A daemon that does not answer is said so — on the screen, or on stderr — and asked again at
// the next poll: the monitor outlives a restart of walkerd.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <string>
#include <thread>

#include "commands.hpp"
#include "daemon_client.hpp"
#include "walker/app/monitor_screen.hpp"
#include "walker/hal/terminal_screen.hpp"

namespace walker::ctl {

namespace {

int screen(const DaemonOptions& o, const std::string& socket, double interval_s, long count) {
  hal::TerminalScreen terminal(STDIN_FILENO, STDOUT_FILENO);
  app::MonitorHistory history;
  app::MonitorFrame frame;
  frame.socket = socket;
  frame.interval_s = interval_s;
  frame.glyphs = hal::utf8Locale() ? app::Glyphs::kUnicode : app::Glyphs::kAscii;
  const auto draw = [&] {
    frame.clock = clockTime();
    const hal::TerminalSize size = terminal.size();
    terminal.draw(app::fitMonitor(app::renderMonitor(history, frame), size.columns, size.rows));
  };
  const auto period = std::chrono::duration<double>(interval_s);
  int last = kExitOk;
  for (long i = 0; count == 0 || i < count; ++i) {
    const auto next = std::chrono::steady_clock::now() + period;
    Outcome r = ask(socket, "status", o.timeout_ms);
    last = r.code;
    if (r.code == kExitOk)
      history.answer(std::move(r.reply), clockTime());
    else
      history.noAnswer(r.problem, clockTime());
    draw();
    if (count != 0 && i + 1 == count) break;
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          next - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      const hal::ScreenEvent e = terminal.wait(static_cast<int>(left.count()));
      if (e == hal::ScreenEvent::kQuit) return kExitOk;
      if (e == hal::ScreenEvent::kRedraw) draw();
    }
  }
  return last;
}

int reports(const DaemonOptions& o, const std::string& socket, double interval_s, long count) {
  int last = kExitOk;
  for (long i = 0; count == 0 || i < count; ++i) {
    if (i > 0) std::this_thread::sleep_for(std::chrono::duration<double>(interval_s));
    const Outcome r = ask(socket, "status", o.timeout_ms);
    last = r.code;
    if (o.json) {
      if (!r.raw.empty()) std::cout << r.raw << "\n";
      if (r.code != kExitOk) std::cerr << "walkerctl: " << r.problem << "\n";
    } else {
      std::cout << "--- " << clockTime() << "\n";
      if (r.code == kExitOk)
        std::cout << r.text;
      else
        std::cerr << "walkerctl: " << r.problem << "\n";
    }
    std::cout.flush();
  }
  return last;
}

}  // namespace

int monitor(const DaemonOptions& o, const std::string& socket, double interval_s, long count) {
  if (!o.json && hal::isTerminal(STDOUT_FILENO)) return screen(o, socket, interval_s, count);
  return reports(o, socket, interval_s, count);
}

}  // namespace walker::ctl
