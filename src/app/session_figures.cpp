// The session report's figures (session_report.hpp): one pass over the cycle records for each
// figure, each in its own function.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include <toml++/toml.h>

#include "cycle_column.hpp"
#include "report_text.hpp"
#include "walker/app/session_report.hpp"
#include "walker/control/fall_trigger.hpp"
#include "walker/control/supervisor.hpp"

namespace walker::app {

namespace {

using control::Mode;
using report::CycleColumn;

/// The record's mode; IDLE for a value that is not one (a damaged or foreign record).
Mode modeOf(double v) {
  if (!std::isfinite(v) || v < 0.0 || v >= static_cast<double>(control::kModeCount))
    return Mode::kIdle;
  return static_cast<Mode>(static_cast<int>(v));
}

bool isMoving(Mode m) {
  return m == Mode::kTrack || m == Mode::kFallGuard || m == Mode::kActive;
}

const char* tierName(double tier) {  // as the events channel and docs/supervisor.md name them
  if (tier == 1.0) return "CAUTION";
  if (tier == 2.0) return "FALL_GUARD";
  return "none";
}

std::string causeName(double cause) {
  if (!std::isfinite(cause) || cause < 1.0 || cause >= static_cast<double>(control::kCauseCount))
    return "";
  return control::toString(static_cast<control::Cause>(static_cast<int>(cause)));
}

std::vector<ModeSpan> modeSpans(const Recording& rec) {
  const CycleColumn t(rec, "t_s"), mode(rec, "mode");
  std::vector<ModeSpan> spans;
  for (std::size_t i = 0; i < rec.cycles; ++i) {
    const Mode m = modeOf(mode[i]);
    if (spans.empty() || spans.back().mode != m) {
      if (!spans.empty()) spans.back().t1_s = t[i];
      spans.push_back({m, t[i], t[i]});
    }
  }
  if (!spans.empty()) spans.back().t1_s = t[rec.cycles - 1];
  return spans;
}

/// Path length counted in steps of kPathStepM (see there), plus the last partial step.
double distanceWalked(const Recording& rec) {
  const CycleColumn x(rec, "meas_x"), y(rec, "meas_y");
  double total = 0.0;
  double ax = std::nan(""), ay = std::nan("");  // the last counted point
  double last = 0.0;                            // from it to the newest point
  for (std::size_t i = 0; i < rec.cycles; ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) continue;
    if (!std::isfinite(ax)) {
      ax = x[i];
      ay = y[i];
      continue;
    }
    last = std::hypot(x[i] - ax, y[i] - ay);
    if (last >= kPathStepM) {
      total += last;
      ax = x[i];
      ay = y[i];
      last = 0.0;
    }
  }
  return total + last;
}

void speedFigures(const Recording& rec, SessionFigures& f) {
  const CycleColumn t(rec, "t_s"), mode(rec, "mode"), vx(rec, "meas_vx"), vy(rec, "meas_vy");
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < rec.cycles; ++i) {
    if (!isMoving(modeOf(mode[i]))) continue;
    if (i + 1 < rec.cycles) f.moving_s += t[i + 1] - t[i];
    const double v = std::hypot(vx[i], vy[i]);
    if (!std::isfinite(v) || v < kMovingSpeedMps) continue;
    sum += v;
    ++n;
    f.peak_speed_mps = std::max(f.peak_speed_mps, v);
  }
  f.mean_speed_mps = n > 0 ? sum / static_cast<double>(n) : 0.0;
}

/// The cycle nearest to t (cycles are in time order).
std::size_t cycleAt(const Recording& rec, const CycleColumn& t, double at) {
  std::size_t lo = 0, hi = rec.cycles;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    (t[mid] <= at ? lo : hi) = mid;
  }
  if (lo + 1 < rec.cycles && std::abs(t[lo + 1] - at) < std::abs(t[lo] - at)) return lo + 1;
  return lo;
}

std::uint8_t sourcesAround(const Recording& rec, const CycleColumn& t, std::size_t at) {
  const CycleColumn risk(rec, "risk_sources"), alarm(rec, "fall_alarm");
  const double t0 = t[at] - kSourceWindowS, t1 = t[at] + kSourceWindowS;
  unsigned bits = 0;
  for (std::size_t i = cycleAt(rec, t, t0); i < rec.cycles && t[i] <= t1; ++i) {
    if (t[i] < t0) continue;
    for (const double v : {risk[i], alarm[i]})
      if (std::isfinite(v) && v > 0.0) bits |= static_cast<unsigned>(v);
  }
  return static_cast<std::uint8_t>(bits & 0x0F);
}

/// What happened at a row's cycle, for people. A FALL_GUARD entry names no cause: it is always
/// the fall alarm (Cause::kFallAlarm, "fall predicted" whatever the source), and the row's
/// sources say which alarm. A mode change that comes with a tier change is named with its cause:
/// it says why the tier ended ("walker and patient stood still: session ended").
std::string rowText(Mode from, Mode to, double tier_from, double tier_to, double cause) {
  std::string what;
  if (to == Mode::kFallGuard && from != Mode::kFallGuard) {
    what = std::string("FALL_GUARD entered from ") + control::toString(from);
  } else if (to != from) {
    what = std::string(control::toString(from)) + " \u2192 " + control::toString(to);
    if (const std::string c = causeName(cause); !c.empty()) what += " (" + c + ")";
  }
  if (tier_to != tier_from)
    what += std::string(what.empty() ? "" : "; ") + "tier " + tierName(tier_from) + " \u2192 " +
            tierName(tier_to);
  return what;
}

std::vector<SessionEvent> riskEvents(const Recording& rec) {
  const CycleColumn t(rec, "t_s"), mode(rec, "mode"), tier(rec, "risk_tier"), cause(rec, "cause"),
      p(rec, "fall_probability");
  std::vector<SessionEvent> events;
  double prev_tier = 0.0;
  Mode prev_mode = Mode::kIdle;
  for (std::size_t i = 0; i < rec.cycles; ++i) {
    const Mode m = modeOf(mode[i]);
    const double k = std::isfinite(tier[i]) ? tier[i] : 0.0;
    const bool entry = m == Mode::kFallGuard && prev_mode != Mode::kFallGuard;
    if (entry || k != prev_tier)
      events.push_back({t[i], i, rowText(prev_mode, m, prev_tier, k, cause[i]), p[i],
                        sourcesAround(rec, t, i), entry});
    prev_tier = k;
    prev_mode = m;
  }
  return events;
}

/// `start_s`: the page's clock starts there (session_report_sections.hpp), and so does a mark's
/// own time in its text.
void addMarks(const Recording& rec, double start_s, std::vector<SessionEvent>& events) {
  const CycleColumn t(rec, "t_s"), p(rec, "fall_probability");
  for (const auto& mark : rec.marks) {
    const auto label = mark.fields.find("label");
    SessionEvent e;
    e.t_s = mark.at_s;
    e.what = "marked by the therapist: " + (label != mark.fields.end() ? label->second : "?");
    if (std::abs(mark.t_s - mark.at_s) >= 0.05)
      e.what += " (marked at " + report::seconds(mark.t_s - start_s) + ")";
    const std::size_t at = cycleAt(rec, t, mark.at_s);
    e.cycle = at;
    e.p_fall = p[at];
    e.sources = sourcesAround(rec, t, at);
    events.push_back(std::move(e));
  }
  std::stable_sort(events.begin(), events.end(),
                   [](const SessionEvent& a, const SessionEvent& b) { return a.t_s < b.t_s; });
}

/// Splits ACTIVE at its entries and exits and at the `learned` events (session_report.hpp).
std::vector<Repetition> repetitions(const Recording& rec) {
  const CycleColumn t(rec, "t_s"), mode(rec, "mode"), rx(rec, "ref_x"), ry(rec, "ref_y"),
      mx(rec, "meas_x"), my(rec, "meas_y");
  std::vector<double> learned;
  for (const auto& e : rec.events)
    if (e.kind == "learned") learned.push_back(e.t_s);
  std::sort(learned.begin(), learned.end());
  auto next_learned = learned.begin();

  std::vector<Repetition> reps;
  double sum_sq = 0.0;
  std::size_t n = 0;
  bool open = false;
  auto close = [&](double t_end, bool was_learned) {
    reps.back().t1_s = t_end;
    reps.back().rms_error_m = n > 0 ? std::sqrt(sum_sq / static_cast<double>(n)) : std::nan("");
    reps.back().learned = was_learned;
    open = false;
  };
  auto start = [&](double t0) {
    reps.push_back({static_cast<int>(reps.size()) + 1, t0, t0, 0.0, false});
    sum_sq = 0.0;
    n = 0;
    open = true;
  };
  for (std::size_t i = 0; i < rec.cycles; ++i) {
    const bool active = modeOf(mode[i]) == Mode::kActive;
    bool learned_now = false;
    while (next_learned != learned.end() && *next_learned <= t[i]) {
      learned_now = true;
      ++next_learned;
    }
    if (learned_now) {
      if (open) {
        close(t[i], true);
      } else if (!reps.empty() && !reps.back().learned) {
        reps.back().learned = true;  // learned as ACTIVE ended: the braking cycles came first
      }
    }
    if (active && !open) start(t[i]);
    if (!active && open) close(t[i], false);
    if (!active) continue;
    const double e2 = std::pow(rx[i] - mx[i], 2) + std::pow(ry[i] - my[i], 2);
    if (std::isfinite(e2)) {
      sum_sq += e2;
      ++n;
    }
  }
  if (open) close(t[rec.cycles - 1], false);
  // A learned event after the recording's last cycle still belongs to the last repetition.
  if (next_learned != learned.end() && !reps.empty()) reps.back().learned = true;
  return reps;
}

void forceFigures(const Recording& rec, SessionFigures& f) {
  for (std::size_t w = 0; w < f.peak_wheel_force_n.size(); ++w) {
    const CycleColumn col(rec, report::kWheelForceFields[w]);
    for (std::size_t i = 0; i < rec.cycles; ++i)
      if (std::isfinite(col[i]))
        f.peak_wheel_force_n[w] = std::max(f.peak_wheel_force_n[w], std::abs(col[i]));
    f.peak_force_n = std::max(f.peak_force_n, f.peak_wheel_force_n[w]);
  }
  f.force_limit = {f.peak_force_n, false};
  // The one key, not the configuration reader: a recording made by another walkerd version may
  // hold keys this one refuses, and its force limit is still the limit it ran with.
  const std::string text = rec.meta("config", "toml");
  if (text.empty()) return;
  try {
    const toml::table config = toml::parse(text);
    if (const auto limit = config["limits"]["max_force_n"].value<double>(); limit && *limit > 0.0)
      f.force_limit = {*limit, true};
  } catch (const toml::parse_error&) {
    // A configuration that does not parse is as good as none: the record's maximum is drawn,
    // and the page says so.
  }
}

std::string problemNote(const McapProblem& p, const SessionFigures& f) {
  std::string note = p.kind == McapProblem::Kind::kTruncated
                         ? "This recording is cut off (the recorder was stopped before it closed "
                           "the file): it was read up to byte "
                         : "This recording is damaged at byte ";
  note += std::to_string(p.offset) + " (" + p.what + "). The report covers what came before: ";
  note += report::seconds(f.start_s) + " to " + report::seconds(f.end_s) + ".";
  return note;
}

void readingNotes(const Recording& rec, SessionFigures& f) {
  if (rec.file.problem) f.notes.push_back(problemNote(*rec.file.problem, f));
  if (!rec.schema_errors.empty())
    f.notes.push_back(std::to_string(rec.schema_errors.size()) +
                      " message(s) did not match their channel's schema and were left out; the "
                      "first: " +
                      rec.schema_errors.front());
}

std::string noSession(const Recording& rec) {
  if (rec.cycles == 0) {
    std::string line = "no session in this recording: it has no /walker/cycle record";
    if (rec.file.problem)
      line += " (reading stopped at byte " + std::to_string(rec.file.problem->offset) + ": " +
              rec.file.problem->what + ")";
    return line;
  }
  return "no session in this recording: none of its " + std::to_string(rec.cycles) +
         " cycles is in TRACK, FALL_GUARD or ACTIVE (the walker never walked)";
}

}  // namespace

std::string fallSourceNames(std::uint8_t sources) {
  static constexpr std::pair<std::uint8_t, const char*> kNames[] = {
      {control::kSourceLstm, "fall predicted"},
      {control::kSourceDisplacement, "lag"},
      {control::kSourceSpeedGap, "speed gap"},
      {control::kSourceLean, "lean"},
  };
  std::string names;
  for (const auto& [bit, name] : kNames)
    if ((sources & bit) != 0) names += (names.empty() ? "" : ", ") + std::string(name);
  return names.empty() ? "\u2013" : names;
}

SessionFigures sessionFigures(const Recording& rec) {
  SessionFigures f;
  f.walker_id = rec.meta("walkerd", "walker_id");
  f.patient_id = rec.meta("walkerd", "patient_id");
  f.started_utc = rec.meta("walkerd", "started_utc");
  f.version = rec.meta("walkerd", "version");
  f.cycles = rec.cycles;
  const std::string threshold = rec.meta("fall_model", "guard_threshold");
  f.guard_threshold = threshold.empty() ? std::nan("") : std::strtod(threshold.c_str(), nullptr);
  f.modes = modeSpans(rec);
  f.has_session = std::any_of(f.modes.begin(), f.modes.end(),
                              [](const ModeSpan& s) { return isMoving(s.mode); });
  if (!f.has_session) {
    f.no_session = noSession(rec);
    return f;
  }
  const CycleColumn t(rec, "t_s");
  f.start_s = t[0];
  f.end_s = t[rec.cycles - 1];
  f.distance_m = distanceWalked(rec);
  speedFigures(rec, f);
  f.events = riskEvents(rec);
  addMarks(rec, f.start_s, f.events);
  f.repetitions = repetitions(rec);
  forceFigures(rec, f);
  readingNotes(rec, f);
  return f;
}

}  // namespace walker::app
