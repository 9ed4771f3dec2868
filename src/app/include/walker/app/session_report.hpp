#pragma once
// The therapist's session report (issue 23, docs/telemetry.md "The session report"): from one
// MCAP recording, the figures a therapist asks of a session — how long, how far, how fast, where
// the walker stepped in — and one self-contained HTML page that shows them on a tablet. Pure: a
// Recording in, figures and text out; reading the file and writing the page are walkerctl's
// (`walkerctl report FILE.mcap -o report.html`, src/walkerctl/report_command.cpp).
//
// The page's sections, each a <section id="...">:
//   summary   walker, patient, date, software version, duration, distance, mean and peak speed
//   path      the measured path against the prescription, one scale on both axes
//   speed     the patient's speed against the walker's over time, the modes shaded behind
//   events    every risk-tier change, FALL_GUARD entry and therapist's mark, with P(fall) and the
//             fall trigger's sources around it; P(fall) ±5 s around each FALL_GUARD entry
//   forces    the commanded wheel forces against the configured limit
//   learning  ACTIVE only: the RMS tracking error of each repetition (the learning curve)
// Everything that comes from the recording (ids, texts, labels) is escaped; the charts are inline
// SVG, the style is inline: the page loads nothing.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "walker/app/mcap_reader.hpp"
#include "walker/control/mode.hpp"

namespace walker::app {

/// Below this speed the walker stands: a wait at the start or a pause in TRACK is not part of
/// the mean speed (the camera's noise alone gives a few mm/s).
inline constexpr double kMovingSpeedMps = 0.05;
/// The distance walked counts a step each time the walker is this far from the last counted
/// point: summing the camera's cycle-to-cycle jitter (~1 mm at 100 Hz) would add metres per hour.
inline constexpr double kPathStepM = 0.05;
/// The fall trigger's sources shown for an event are those active this long before or after it:
/// the lag that raises a tier builds up before the tier changes, and FALL_GUARD holds after.
inline constexpr double kSourceWindowS = 1.0;

/// Consecutive cycles in one mode.
struct ModeSpan {
  control::Mode mode = control::Mode::kIdle;
  double t0_s = 0.0;  // the first cycle's t_s
  double t1_s = 0.0;  // the next span's first t_s (the last cycle's, for the last span)
};

/// A row of the events table: a risk-tier change, a FALL_GUARD entry (one row when both happen
/// in the same cycle), or a therapist's mark.
struct SessionEvent {
  double t_s = 0.0;
  std::size_t cycle = 0;  // the cycle it happened at (a mark: the cycle nearest the moment)
  std::string what;     // "tier none → CAUTION", "FALL_GUARD entered from TRACK (fall predicted)"
  double p_fall = 0.0;  // fall_probability at the cycle; NaN without one
  std::uint8_t sources = 0;  // control::FallSource bits within ±kSourceWindowS
  bool fall_guard_entry = false;
};

/// An ACTIVE repetition: from an ACTIVE entry (or a `learned` event inside ACTIVE) to the exit
/// (or the next `learned` event).
struct Repetition {
  int number = 0;  // from 1
  double t0_s = 0.0;
  double t1_s = 0.0;
  double rms_error_m = 0.0;  // RMS of |ref − meas| position over its cycles
  bool learned = false;      // a `learned` event closed it (else it was abandoned)
};

struct ForceLimit {
  double newtons = 0.0;
  bool from_config = false;  // [limits] max_force_n of the recording's `config` metadata; else
                             // the largest commanded |force| of the recording
};

struct SessionFigures {
  /// False: no /walker/cycle record, or none in a moving mode (TRACK, FALL_GUARD, ACTIVE);
  /// `no_session` then says which, in one line.
  bool has_session = false;
  std::string no_session;
  std::string walker_id, patient_id, started_utc, version;  // "" where the metadata lacks it
  std::size_t cycles = 0;
  double start_s = 0.0;         // first cycle's t_s
  double end_s = 0.0;           // last cycle's t_s
  double moving_s = 0.0;        // time in TRACK, FALL_GUARD and ACTIVE
  double distance_m = 0.0;      // path length of meas_x, meas_y
  double mean_speed_mps = 0.0;  // |meas_vx, meas_vy| over the moving cycles (kMovingSpeedMps)
  double peak_speed_mps = 0.0;
  std::vector<ModeSpan> modes;
  std::vector<SessionEvent> events;  // in time order
  std::vector<Repetition> repetitions;
  ForceLimit force_limit;
  double guard_threshold = 0.0;  // the fall model's FALL_GUARD threshold; NaN without one
  std::array<double, 4> peak_wheel_force_n{};  // largest commanded |f1| … |f4|
  double peak_force_n = 0.0;                   // the largest of them
  /// What the reader could not read (a truncated or damaged file, messages against their
  /// schema), for a visible note on the page.
  std::vector<std::string> notes;

  double duration_s() const { return end_s - start_s; }
};

SessionFigures sessionFigures(const Recording& rec);

struct SessionReport {
  SessionFigures figures;
  std::string html;  // empty when !figures.has_session
};

SessionReport sessionReport(const Recording& rec);

/// "fall predicted, lag, speed gap, lean" for FallSource bits; "–" for none.
std::string fallSourceNames(std::uint8_t sources);

}  // namespace walker::app
