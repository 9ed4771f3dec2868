#pragma once
// walkerctl monitor's screen (docs/daemon.md, "walkerctl monitor"): walkerd's `status` replies
// drawn as one view of 80 columns × 24 rows for the person watching the walker, in the manner of
// top — mode, armed, health, the risk tier and its sources, P(fall) with its recent history, the
// walker's and the patient's velocity, the four wheel forces against their limit, each input's
// age and rate, the last window's lateness and compute p99, the last transitions and their
// causes. Pure: JSON in, lines out; the terminal (escape codes, keys, size) is
// hal/terminal_screen.hpp's, the polling walkerctl's. Scripts read `status --json` instead.
//
// What a reply lacks (an older walkerd, a key of another issue not there yet) shows as "--",
// never as a made-up value; a non-finite number (JSON null) likewise.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace walker::app {

inline constexpr int kMonitorColumns = 80;
inline constexpr int kMonitorRows = 24;

/// Unicode block and box characters (a UTF-8 terminal), or plain ASCII for any other.
enum class Glyphs : std::uint8_t { kUnicode, kAscii };

/// What the monitor has seen so far: the newest and the previous answer (an input's rate is the
/// difference of its counter between the two over the difference of their loop time t_s, so it
/// is the daemon's rate whatever the poll interval or the machine's load), P(fall) of the last
/// kFallPolls polls, and the polls that went unanswered since the last answer.
class MonitorHistory {
 public:
  static constexpr std::size_t kFallPolls = 40;

  /// An {"ok":true} status reply, received at `clock` (HH:MM:SS).
  void answer(nlohmann::ordered_json status, const std::string& clock);
  /// A poll without an answer: `problem` says why (walkerd not running, no reply in time, ...).
  void noAnswer(const std::string& problem, const std::string& clock);

  const std::optional<nlohmann::ordered_json>& current() const noexcept { return current_; }
  const std::optional<nlohmann::ordered_json>& previous() const noexcept { return previous_; }
  /// Oldest first; NaN for a poll that got no probability (no answer, no model).
  const std::deque<double>& fallHistory() const noexcept { return fall_; }
  /// The polls that failed since the last answer (0: the last poll was answered).
  int failures() const noexcept { return failures_; }
  const std::string& problem() const noexcept { return problem_; }
  const std::string& failingSince() const noexcept { return failing_since_; }
  const std::string& lastAnswerClock() const noexcept { return answered_at_; }

 private:
  void pushFall(double p);

  std::optional<nlohmann::ordered_json> current_, previous_;
  std::deque<double> fall_;
  int failures_ = 0;
  std::string problem_, failing_since_, answered_at_;
};

/// The frame's own facts: where it asks, when, how often, with which characters.
struct MonitorFrame {
  std::string socket;
  std::string clock;  // now, HH:MM:SS
  double interval_s = 1.0;
  Glyphs glyphs = Glyphs::kUnicode;
};

/// Exactly kMonitorRows lines of at most kMonitorColumns columns each, no line breaks in them.
std::vector<std::string> renderMonitor(const MonitorHistory& history, const MonitorFrame& frame);

/// The screen for a terminal of `columns` × `rows`: as it is when it fits; else every line cut
/// to the width, the rows beyond the height left out, and the third row (always empty on the
/// full screen) saying what was cut. At most `rows` lines of at most `columns` columns.
std::vector<std::string> fitMonitor(std::vector<std::string> lines, int columns, int rows);

}  // namespace walker::app
