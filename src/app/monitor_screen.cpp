#include "walker/app/monitor_screen.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <initializer_list>
#include <limits>
#include <utility>

#include "walker/util/text_columns.hpp"

namespace walker::app {

namespace {

using Json = nlohmann::ordered_json;
using util::clipColumns;
using util::displayColumns;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kWidth = kMonitorColumns;
constexpr std::size_t kLabel = 10;  // the left column's labels
constexpr int kBarHalf = 10;        // a force bar's cells on each side of zero
constexpr std::size_t kShownTransitions = 4;

struct GlyphSet {
  const char* spark[8];
  const char* gap;  // a poll without a probability
  const char* arrow;
  const char* bar_empty;
  const char* bar_fill;
  const char* bar_zero;
  const char* bar_over;  // the force is beyond its limit
  const char* plus_minus;
  const char* theta;
  const char* ellipsis;
};

constexpr GlyphSet kUnicode{
    {"▁", "▂", "▃", "▄", "▅", "▆", "▇", "█"}, " ", "→", "·", "█", "│", "!", "±", "θ", "…"};
constexpr GlyphSet kAscii{
    {"_", ".", ":", "-", "=", "+", "*", "#"}, " ", "->", ".", "#", "|", "!", "+-", "th", "~"};

const GlyphSet& glyphsOf(Glyphs g) noexcept {
  return g == Glyphs::kAscii ? kAscii : kUnicode;
}

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* fmt, ...) {
  char text[256];
  va_list args;
  va_start(args, fmt);
  const int n = std::vsnprintf(text, sizeof text, fmt, args);
  va_end(args);
  return n < 0 ? std::string() : std::string(text, std::min<std::size_t>(sizeof text - 1, n));
}

// --- the reply, read without ever throwing: what is not there is nullptr / NaN / "--" --------

const Json* find(const Json* j, std::initializer_list<const char*> path) noexcept {
  for (const char* key : path) {
    if (j == nullptr || !j->is_object()) return nullptr;
    const auto it = j->find(key);
    if (it == j->end()) return nullptr;
    j = &*it;
  }
  return j;
}

double number(const Json* j) noexcept {
  return j != nullptr && j->is_number() ? j->get<double>() : kNaN;
}

std::optional<std::uint64_t> counter(const Json* j) noexcept {
  if (j == nullptr || !j->is_number_integer()) return std::nullopt;
  if (j->is_number_unsigned()) return j->get<std::uint64_t>();
  const auto v = j->get<std::int64_t>();
  return v < 0 ? std::nullopt : std::optional<std::uint64_t>(static_cast<std::uint64_t>(v));
}

std::string text(const Json* j, const char* missing = "--") {
  return j != nullptr && j->is_string() ? j->get<std::string>() : std::string(missing);
}

std::string countText(const Json* j) {
  const auto c = counter(j);
  return c ? std::to_string(*c) : std::string("--");
}

// --- layout ---------------------------------------------------------------------------------

std::string padRight(std::string s, std::size_t columns) {
  const std::size_t have = displayColumns(s);
  if (have < columns) s.append(columns - have, ' ');
  return s;
}

std::string padLeft(const std::string& s, std::size_t columns) {
  const std::size_t have = displayColumns(s);
  return have < columns ? std::string(columns - have, ' ') + s : s;
}

std::string label(const std::string& name) {
  return padRight(name, kLabel);
}

/// The line cut to the screen's width, an ellipsis saying so.
std::string fitLine(const std::string& line, const GlyphSet& g) {
  if (displayColumns(line) <= kWidth) return line;
  return clipColumns(line, kWidth - displayColumns(g.ellipsis)) + g.ellipsis;
}

/// `left`, and `right` flush with the right edge; `left` gives way when both do not fit.
std::string leftRight(const std::string& left, const std::string& right, const GlyphSet& g) {
  const std::size_t r = displayColumns(right);
  const std::size_t room = kWidth > r + 1 ? kWidth - r - 1 : 0;
  std::string l = left;
  if (displayColumns(l) > room) l = clipColumns(l, room > 1 ? room - 1 : 0) + g.ellipsis;
  return padRight(l, kWidth - r) + right;
}

/// The end of `s` in at most `columns` columns (a long socket path keeps its file name).
std::string tail(const std::string& s, std::size_t columns, const GlyphSet& g) {
  const std::size_t have = displayColumns(s);
  if (have <= columns) return s;
  std::size_t drop = have - columns + displayColumns(g.ellipsis);
  std::size_t i = 0;
  while (i < s.size() && drop > 0) {
    ++i;
    while (i < s.size() && util::isUtf8Continuation(s[i]))
      ++i;
    --drop;
  }
  return g.ellipsis + s.substr(i);
}

/// A number with `decimals` (and its sign when `sign`) in `columns`, or "--" where there is none.
std::string fixed(double v, int decimals, std::size_t columns, bool sign = false) {
  if (!std::isfinite(v)) return padLeft("--", columns);
  return padLeft(sign ? format("%+.*f", decimals, v) : format("%.*f", decimals, v), columns);
}

std::string ageText(const Json* j) {
  if (j != nullptr && j->is_null()) return padLeft("never", 9);
  const double a = number(j);
  if (!std::isfinite(a)) return padLeft("--", 9);
  if (a < 1.0) return format("%6.1f ms", a * 1e3);
  if (a < 1000.0) return format("%6.1f s ", a);
  return padLeft(">999 s ", 9);
}

std::string microseconds(double us) {
  if (!std::isfinite(us)) return "--";
  if (us < 10000.0) return format("%.0f us", us);
  return format("%.1f ms", us * 1e-3);
}

std::string agoText(double seconds) {
  const double d = std::max(0.0, seconds);
  if (d < 600.0) return format("%5.1f s", d);
  if (d < 36000.0) return format("%4.0f min", d / 60.0);
  return format("%4.0f h", d / 3600.0);
}

std::string upper(std::string s) {
  for (char& c : s)
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  return s;
}

// --- the rows -------------------------------------------------------------------------------

struct Reply {
  const Json* now;
  const Json* before;  // the previous answer, for the rates (nullptr: none)
};

std::string titleRow(const Json& s, const MonitorFrame& f, const GlyphSet& g) {
  // The most important first: a cut title loses the least.
  std::string left = "walkerd  " + text(find(&s, {"mode"}));
  const Json* latched = find(&s, {"latched_fault"});
  const std::string fault =
      latched != nullptr && latched->is_string() ? latched->get<std::string>() : "";
  if (!fault.empty()) left += "  FAULT: " + fault;
  const Json* armed = find(&s, {"armed"});
  if (armed != nullptr && armed->is_boolean())
    left += armed->get<bool>() ? "  armed" : "  disarmed";
  const std::string phase = text(find(&s, {"phase"}), "none");
  if (phase != "none") left += "  " + phase;
  const std::string health = text(find(&s, {"health"}));
  if (health == "none")
    left += "  health ok";
  else if (health != fault)
    left += "  health: " + health;
  const Json* enabled = find(&s, {"forces", "enabled"});
  if (enabled != nullptr && enabled->is_boolean())
    left += enabled->get<bool>() ? "  drives on" : "  drives off";
  return leftRight(left, f.clock, g);
}

std::string whereRow(const Json& s, const MonitorFrame& f, const GlyphSet& g) {
  std::string line = "t " + fixed(number(find(&s, {"t_s"})), 1, 0) + " s  cycle " +
                     countText(find(&s, {"loop", "cycles"})) + "  every " +
                     format("%g", f.interval_s) + " s  q: quit  socket ";
  const std::size_t used = displayColumns(line);
  return line + tail(f.socket, used < kWidth ? kWidth - used : 0, g);
}

std::string riskRow(const Json& s, const GlyphSet& g) {
  const Json* risk = find(&s, {"risk"});
  if (risk == nullptr) return label("risk") + "--";
  const std::string tier = text(find(risk, {"tier"}));
  std::string left = label("risk") + (tier == "none" ? tier : upper(tier));
  const Json* sources = find(risk, {"sources"});
  if (sources != nullptr && sources->is_array() && !sources->empty()) {
    std::string names;
    for (const Json& n : *sources)
      names += (names.empty() ? "" : ", ") + (n.is_string() ? n.get<std::string>() : "?");
    left += "  (" + names + ")";
  }
  std::string guard = "--";
  if (const Json* e = find(risk, {"fall_guard_entries"}); e != nullptr && e->is_object()) {
    std::uint64_t sum = 0;
    bool all = true;
    for (const auto& [name, v] : e->items()) {
      const auto c = counter(&v);
      all = all && c.has_value();
      sum += c.value_or(0);
    }
    if (all) guard = std::to_string(sum);
  }
  return leftRight(
      left,
      "entered: caution " + countText(find(risk, {"caution_entries"})) + ", fall_guard " + guard,
      g);
}

std::string fallRow(const Json& s, const MonitorHistory& h, const GlyphSet& g) {
  const Json* loaded = find(&s, {"fall", "model_loaded"});
  if (loaded != nullptr && loaded->is_boolean() && !loaded->get<bool>())
    return label("P(fall)") + "no fall model loaded: the walker will not move";
  std::string spark;
  const std::deque<double>& history = h.fallHistory();
  spark.append(MonitorHistory::kFallPolls - std::min(history.size(), MonitorHistory::kFallPolls),
               ' ');
  double max = kNaN;
  for (const double p : history) {
    if (!std::isfinite(p)) {
      spark += g.gap;
      continue;
    }
    max = std::isfinite(max) ? std::max(max, p) : p;
    spark += g.spark[std::clamp(static_cast<int>(std::floor(p * 8.0)), 0, 7)];
  }
  const Json* alarm = find(&s, {"fall", "alarm"});
  const bool alarmed = alarm != nullptr && alarm->is_boolean() && alarm->get<bool>();
  return label("P(fall)") + fixed(number(find(&s, {"fall", "probability"})), 3, 5) + "  " + spark +
         "  max " + fixed(max, 3, 5) + (alarmed ? "  ALARM" : "");
}

std::string velocityRow(const char* name, const Json* v, const GlyphSet& g) {
  const double vx = number(find(v, {"vx_mps"})), vy = number(find(v, {"vy_mps"}));
  return padRight(name, 9) + "vx " + fixed(vx, 2, 5, true) + "  vy " + fixed(vy, 2, 5, true) +
         " m/s  v" + g.theta + " " + fixed(number(find(v, {"vth_rps"})), 2, 5, true) +
         " rad/s  speed " + fixed(std::hypot(vx, vy), 2, 4) + " m/s";
}

std::string forceBar(double f, double limit, const GlyphSet& g) {
  std::string cells[2 * kBarHalf + 1];
  for (std::string& c : cells)
    c = g.bar_empty;
  cells[kBarHalf] = g.bar_zero;
  if (std::isfinite(f) && std::isfinite(limit) && limit > 0.0) {
    const double share = std::min(std::abs(f) / limit, 1.0);
    const int n = static_cast<int>(std::lround(share * kBarHalf));
    const int side = f < 0.0 ? -1 : 1;
    for (int k = 1; k <= n; ++k)
      cells[kBarHalf + side * k] = g.bar_fill;
    if (std::abs(f) > limit * (1.0 + 1e-9)) cells[kBarHalf + side * kBarHalf] = g.bar_over;
  }
  std::string bar;
  for (const std::string& c : cells)
    bar += c;
  return bar;
}

std::string forceCell(const Json& s, std::size_t i, const GlyphSet& g) {
  const Json* command = find(&s, {"forces", "command_n"});
  const double f = command != nullptr && command->is_array() && command->size() > i
                       ? number(&(*command)[i])
                       : kNaN;
  return "f" + std::to_string(i + 1) + " " + fixed(f, 1, 5, true) + " " +
         forceBar(f, number(find(&s, {"forces", "limit_n"})), g);
}

/// Events per second of loop time between the two answers, or "--" (no earlier answer, the
/// loop's time did not advance, a restarted daemon whose counters went back).
std::string rateText(const Reply& r, std::initializer_list<const char*> path) {
  if (r.before == nullptr) return padLeft("--", 9);
  const auto now = counter(find(r.now, path)), then = counter(find(r.before, path));
  const double dt = number(find(r.now, {"t_s"})) - number(find(r.before, {"t_s"}));
  if (!now || !then || *now < *then || !(dt > 0.0)) return padLeft("--", 9);
  return format("%7.1f/s", static_cast<double>(*now - *then) / dt);
}

std::string inputRow(const char* name, const Reply& r, const char* input, const char* counter_key,
                     const std::string& counters) {
  return padRight(std::string("  ") + name, kLabel) +
         ageText(find(r.now, {"inputs", input, "age_s"})) + "  " +
         rateText(r, {"inputs", input, counter_key}) + "  " + counters;
}

std::string loopRow(const Json& s) {
  const Json* lateness = find(&s, {"loop", "lateness_window"});
  const Json* compute = find(&s, {"loop", "compute_window"});
  const std::string overruns = "  overruns " + countText(find(&s, {"loop", "overruns"}));
  const auto end = counter(find(lateness, {"end_cycle"}));
  if (!end) return label("loop") + "lateness p99 --  compute p99 --" + overruns;
  if (*end == 0) return label("loop") + "p99: no window of cycles completed yet" + overruns;
  return label("loop") + "lateness p99 " +
         microseconds(number(find(lateness, {"timing", "p99_us"}))) + "  compute p99 " +
         microseconds(number(find(compute, {"timing", "p99_us"}))) + "  (last " +
         countText(find(lateness, {"timing", "count"})) + " cycles)" + overruns;
}

void transitionRows(const Json& s, const GlyphSet& g, std::vector<std::string>& rows) {
  std::uint64_t total = 0;
  bool counted = false;
  if (const Json* by = find(&s, {"transitions"}); by != nullptr && by->is_object()) {
    counted = true;
    for (const auto& [cause, n] : by->items())
      total += counter(&n).value_or(0);
  }
  rows.push_back("transitions  " +
                 (counted ? std::to_string(total) + " since walkerd started" : std::string("--")) +
                 "; the last, newest at the bottom:");
  const Json* recent = find(&s, {"recent_transitions"});
  std::vector<std::string> lines;
  if (recent == nullptr || !recent->is_array()) {
    lines.emplace_back("  --");
  } else if (recent->empty()) {
    lines.emplace_back("  none yet");
  } else {
    const double now = number(find(&s, {"t_s"}));
    const std::size_t first =
        recent->size() > kShownTransitions ? recent->size() - kShownTransitions : 0;
    for (std::size_t i = first; i < recent->size(); ++i) {
      const Json& e = (*recent)[i];
      const std::string ago = std::isfinite(now) ? agoText(now - number(find(&e, {"t_s"}))) : "--";
      lines.push_back(fitLine(
          "  " + padLeft(ago, 9) + " ago  " +
              padRight(text(find(&e, {"from"})) + " " + g.arrow + " " + text(find(&e, {"to"})),
                       24) +
              "  " + text(find(&e, {"cause"})),
          g));
    }
  }
  for (std::string& l : lines)
    rows.push_back(std::move(l));
}

std::vector<std::string> answered(const MonitorHistory& h, const MonitorFrame& f,
                                  const GlyphSet& g) {
  const Json& s = *h.current();
  const Reply r{&s, h.previous() ? &*h.previous() : nullptr};
  std::vector<std::string> rows;
  rows.push_back(titleRow(s, f, g));
  rows.push_back(whereRow(s, f, g));
  rows.emplace_back();
  rows.push_back(riskRow(s, g));
  rows.push_back(fallRow(s, h, g));
  rows.emplace_back();
  rows.push_back(label("velocity") +
                 velocityRow("walker", find(&s, {"motion", "walker_velocity"}), g));
  rows.push_back(label("") + velocityRow("patient", find(&s, {"motion", "patient_velocity"}), g));
  rows.emplace_back();
  const double limit = number(find(&s, {"forces", "limit_n"}));
  rows.push_back(label("forces N") + forceCell(s, 0, g) + "   " + forceCell(s, 1, g));
  rows.push_back(label(std::isfinite(limit) ? g.plus_minus + format("%.0f", limit) : "--") +
                 forceCell(s, 2, g) + "   " + forceCell(s, 3, g));
  rows.emplace_back();
  rows.push_back(label("inputs") + padLeft("age", 9) + "  " + padLeft("rate", 9) + "  counters");
  const Json* imu = find(&s, {"inputs", "imu"});
  rows.push_back(inputRow("imu", r, "imu", "samples",
                          "samples " + countText(find(imu, {"samples"})) + ", lost " +
                              countText(find(imu, {"lost"})) + ", checksum errors " +
                              countText(find(imu, {"checksum_errors"}))));
  const Json* udp = find(&s, {"inputs", "udp"});
  rows.push_back(inputRow("speed", r, "patient_speed", "updates",
                          "patient (IR); udp accepted " + countText(find(udp, {"accepted"})) +
                              ", rejected " + countText(find(udp, {"rejected"}))));
  rows.push_back(inputRow("pose", r, "robot_pose", "updates", "walker (camera)"));
  const Json* drives = find(&s, {"inputs", "drives"});
  rows.push_back(inputRow("drives", r, "drives", "feedback_frames",
                          "bus " + text(find(drives, {"bus"})) + ", error frames " +
                              countText(find(drives, {"error_frames"})) + ", faults " +
                              countText(find(drives, {"fault_frames"}))));
  rows.emplace_back();
  rows.push_back(loopRow(s));
  transitionRows(s, g, rows);
  return rows;
}

/// Word-wrapped to the screen's width, at most `max_rows` rows.
std::vector<std::string> wrap(const std::string& text, std::size_t max_rows, const GlyphSet& g) {
  std::vector<std::string> rows;
  std::string row;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find(' ', start);
    if (end == std::string::npos) end = text.size();
    const std::string word = text.substr(start, end - start);
    if (!row.empty() && displayColumns(row) + 1 + displayColumns(word) > kWidth) {
      rows.push_back(row);
      row.clear();
    }
    row += (row.empty() ? "" : " ") + word;
    start = end + 1;
  }
  if (!row.empty()) rows.push_back(row);
  if (rows.size() > max_rows) {
    rows.resize(max_rows);
    rows.back() = fitLine(rows.back() + std::string(kWidth, ' '), g);
  }
  for (std::string& r : rows)
    r = fitLine(r, g);
  return rows;
}

std::vector<std::string> unanswered(const MonitorHistory& h, const MonitorFrame& f,
                                    const GlyphSet& g) {
  std::vector<std::string> rows;
  const std::string every = format("%g", f.interval_s);
  if (h.failures() == 0) {
    rows.push_back(leftRight("walkerd  waiting for its first answer", f.clock, g));
    return rows;
  }
  rows.push_back(leftRight("walkerd  NO ANSWER  asking again every " + every + " s", f.clock, g));
  std::string where = "since " + h.failingSince() + ", " + std::to_string(h.failures()) +
                      (h.failures() == 1 ? " poll" : " polls") + " unanswered  q: quit  socket ";
  rows.push_back(where + tail(f.socket, kWidth - std::min(kWidth, displayColumns(where)), g));
  rows.emplace_back();
  for (std::string& r : wrap(h.problem(), 3, g))
    rows.push_back(std::move(r));
  rows.emplace_back();
  if (h.current()) {
    const Json& s = *h.current();
    rows.push_back(fitLine("its last answer, at " + h.lastAnswerClock() + ": " +
                               text(find(&s, {"mode"})) + ", t " +
                               fixed(number(find(&s, {"t_s"})), 1, 0) + " s",
                           g));
    rows.emplace_back("(the rest of it is not shown: it may no longer be true)");
  } else {
    rows.emplace_back("no answer from this walkerd yet");
  }
  return rows;
}

}  // namespace

void MonitorHistory::pushFall(double p) {
  fall_.push_back(p);
  while (fall_.size() > kFallPolls)
    fall_.pop_front();
}

void MonitorHistory::answer(nlohmann::ordered_json status, const std::string& clock) {
  const Json* fall = find(&status, {"fall", "probability"});
  const Json* loaded = find(&status, {"fall", "model_loaded"});
  const bool model = loaded == nullptr || !loaded->is_boolean() || loaded->get<bool>();
  pushFall(model ? number(fall) : kNaN);
  // A rate across a silence would mix two runs (walkerd may come back restarted): none.
  if (failures_ == 0)
    previous_ = std::move(current_);
  else
    previous_.reset();
  current_ = std::move(status);
  failures_ = 0;
  problem_.clear();
  failing_since_.clear();
  answered_at_ = clock;
}

void MonitorHistory::noAnswer(const std::string& problem, const std::string& clock) {
  pushFall(kNaN);
  if (failures_ == 0) failing_since_ = clock;
  ++failures_;
  problem_ = problem;
}

std::vector<std::string> renderMonitor(const MonitorHistory& history, const MonitorFrame& frame) {
  const GlyphSet& g = glyphsOf(frame.glyphs);
  std::vector<std::string> rows = history.current() && history.failures() == 0
                                      ? answered(history, frame, g)
                                      : unanswered(history, frame, g);
  rows.resize(kMonitorRows);
  for (std::string& r : rows)
    r = fitLine(r, g);
  return rows;
}

std::vector<std::string> fitMonitor(std::vector<std::string> lines, int columns, int rows) {
  if (columns <= 0 || rows <= 0) return {};
  if (columns >= kMonitorColumns && rows >= kMonitorRows) return lines;
  if (lines.size() > 2)
    lines[2] = "terminal " + std::to_string(columns) + "x" + std::to_string(rows) +
               " is smaller than 80x24: the screen is cut";
  if (lines.size() > static_cast<std::size_t>(rows)) lines.resize(static_cast<std::size_t>(rows));
  for (std::string& l : lines)
    l = clipColumns(l, static_cast<std::size_t>(columns));
  return lines;
}

}  // namespace walker::app
