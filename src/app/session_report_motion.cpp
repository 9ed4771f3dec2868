// The session report's motion sections: the path, the speeds, the wheel forces
// (session_report.hpp).
#include <cmath>
#include <iterator>
#include <string>

#include "cycle_column.hpp"
#include "report_text.hpp"
#include "session_report_sections.hpp"
#include "svg_chart.hpp"

namespace walker::app::report {

namespace {

using control::Mode;

const char* bandColor(Mode m) {
  switch (m) {
    case Mode::kTrack:
      return "#e3edf8";
    case Mode::kFallGuard:
      return "#f9d9d9";
    case Mode::kActive:
      return "#e1f3e1";
    case Mode::kSafeStop:
      return "#e6e6e6";
    case Mode::kIdle:
      break;
  }
  return "";
}

/// The modes as shaded bands (IDLE left white: nothing happens in it).
std::vector<ChartBand> modeBands(const SessionFigures& f) {
  std::vector<ChartBand> bands;
  for (const auto& s : f.modes)
    if (s.mode != Mode::kIdle)
      bands.push_back(
          {s.t0_s - f.start_s, s.t1_s - f.start_s, control::toString(s.mode), bandColor(s.mode)});
  return bands;
}

/// The prescription only where the controller followed it: in FALL_GUARD and while braking the
/// record's reference is the patient's velocity or the braking ramp (docs/telemetry.md).
std::vector<double> prescribed(const Recording& rec, std::string_view field) {
  const CycleColumn mode(rec, "mode"), phase(rec, "phase");
  std::vector<double> v = columnValues(rec, field);
  for (std::size_t i = 0; i < rec.cycles; ++i) {
    const bool follows = (mode[i] == 1.0 || mode[i] == 3.0) && !(phase[i] > 0.0);
    if (!follows) v[i] = std::nan("");
  }
  return v;
}

std::string chartWithLegend(const Chart& c) {
  return svgChart(c) + chartLegend(c);
}

}  // namespace

std::string pathSection(const Recording& rec, const SessionFigures& f) {
  Chart c;
  c.id = "path";
  c.title = "The walker's measured path and the prescribed path";
  c.x_label = "x (m)";
  c.y_label = "y (m)";
  c.equal_scale = true;
  c.height = 560;
  c.series.push_back({"prescribed path", kPrescriptionColor, prescribed(rec, "ref_x"),
                      prescribed(rec, "ref_y"), true, false});
  c.series.push_back({"walked (measured)", kWalkerColor, columnValues(rec, "meas_x"),
                      columnValues(rec, "meas_y"), false, false});
  const CycleColumn x(rec, "meas_x"), y(rec, "meas_y");
  c.markers.push_back({x[0], y[0], "start", "#2e7d32"});
  for (const auto& e : f.events)
    if (e.fall_guard_entry)
      c.markers.push_back(
          {x[e.cycle], y[e.cycle], "FALL_GUARD at " + seconds(e.t_s - f.start_s), kFallGuardColor});
  std::string html = "<section id=\"path\">\n<h2>Path</h2>\n" + chartWithLegend(c);
  html +=
      "<p class=\"quiet\">Seen from above, one metre as long across as up. Green: the start; "
      "red: where FALL_GUARD took over. The prescription is drawn where the walker followed "
      "it (TRACK, ACTIVE).</p>\n</section>\n";
  return html;
}

std::string speedSection(const Recording& rec, const SessionFigures& f) {
  Chart c;
  c.id = "speed";
  c.title = "The patient's speed and the walker's over time";
  c.x_label = "time (s)";
  c.y_label = "speed (m/s)";
  c.y_min = 0.0;
  c.y_max = 0.1;
  const std::vector<double> t = pageTimes(rec, f);
  c.series.push_back({"patient (IR sensor)", kPatientColor, t,
                      magnitudes(rec, "patient_meas_vx", "patient_meas_vy"), false, false});
  c.series.push_back(
      {"walker (measured)", kWalkerColor, t, magnitudes(rec, "meas_vx", "meas_vy"), false, false});
  c.bands = modeBands(f);
  std::string html = "<section id=\"speed\">\n<h2>Speed</h2>\n" + chartWithLegend(c);
  html +=
      "<p class=\"quiet\">The walker's mode is shaded behind. Where the patient's speed falls "
      "below the walker's, the walker is pulling away from him.</p>\n</section>\n";
  return html;
}

std::string forcesSection(const Recording& rec, const SessionFigures& f) {
  static constexpr const char* kWheelColors[] = {"#1f5fa8", "#d9730d", "#2e7d32", "#7b1fa2"};
  Chart c;
  c.id = "forces";
  c.title = "Commanded wheel forces against their limit";
  c.x_label = "time (s)";
  c.y_label = "force (N)";
  const std::vector<double> t = pageTimes(rec, f);
  for (std::size_t w = 0; w < std::size(kWheelForceFields); ++w)
    c.series.push_back({"wheel " + std::to_string(w + 1), kWheelColors[w], t,
                        columnValues(rec, kWheelForceFields[w]), false, false});
  const double limit = f.force_limit.newtons;
  if (limit > 0.0) {
    c.rules.push_back({limit, "limit " + newtons(limit), kFallGuardColor, false});
    c.rules.push_back({-limit, "\u2212limit", kFallGuardColor, false});
  }
  std::string html = "<section id=\"forces\">\n<h2>Wheel forces</h2>\n" + chartWithLegend(c);
  html += "<p>";
  html += f.force_limit.from_config
              ? "Limit " + escapeHtml(newtons(limit)) +
                    ", from the recording's configuration (<code>[limits] max_force_n</code>)."
              : "The recording's configuration names no force limit: the lines show the largest "
                "commanded force instead, " +
                    escapeHtml(newtons(limit)) + ".";
  html +=
      "</p>\n<div class=\"scroll\"><table>\n<tr><th>wheel</th><th class=\"num\">largest "
      "|force|</th><th class=\"num\">of the limit</th></tr>\n";
  for (std::size_t w = 0; w < f.peak_wheel_force_n.size(); ++w) {
    const double peak = f.peak_wheel_force_n[w];
    html += "<tr><td>" + std::to_string(w + 1) + "</td><td class=\"num\">" +
            escapeHtml(newtons(peak)) + "</td><td class=\"num\">" +
            escapeHtml(limit > 0.0 ? number(100.0 * peak / limit, 0) + " %" : "\u2013") +
            "</td></tr>\n";
  }
  html += "</table></div>\n</section>\n";
  return html;
}

}  // namespace walker::app::report
