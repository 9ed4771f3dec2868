// The session report's events and learning sections (session_report.hpp).
#include <algorithm>
#include <cmath>
#include <string>

#include "report_text.hpp"
#include "session_report_sections.hpp"
#include "svg_chart.hpp"

namespace walker::app::report {

namespace {

/// P(fall) is drawn this long before and after each FALL_GUARD entry: the predictor's rise that
/// led to it and whether the walker's response calmed it.
constexpr double kAroundEntryS = 5.0;
/// A session with many entries gets a chart for the first ones only; the table lists all.
constexpr std::size_t kMaxEntryCharts = 12;

std::string eventRow(const SessionEvent& e, const SessionFigures& f) {
  return "<tr><td class=\"num\">" + escapeHtml(seconds(e.t_s - f.start_s)) + "</td><td>" +
         escapeHtml(e.what) + "</td><td class=\"num\">" + escapeHtml(probability(e.p_fall)) +
         "</td><td>" + escapeHtml(fallSourceNames(e.sources)) + "</td></tr>\n";
}

std::string entryChart(const Recording& rec, const SessionFigures& f, const SessionEvent& e,
                       std::size_t number) {
  const std::vector<double> t = pageTimes(rec, f);
  const std::vector<double> p = columnValues(rec, "fall_probability");
  const double at = e.t_s - f.start_s;
  Chart c;
  c.id = "pfall-" + std::to_string(number);
  c.title = "P(fall) around the FALL_GUARD entry at " + seconds(at);
  c.x_label = "time from the entry (s)";
  c.y_label = "P(fall)";
  c.y_min = 0.0;
  c.y_max = 1.0;
  c.height = 260;
  ChartSeries s{"P(fall)", kFallGuardColor, {}, {}, false, false};
  const auto first = std::lower_bound(t.begin(), t.end(), at - kAroundEntryS);
  for (auto it = first; it != t.end() && *it <= at + kAroundEntryS; ++it) {
    s.x.push_back(*it - at);
    s.y.push_back(p[static_cast<std::size_t>(it - t.begin())]);
  }
  c.series.push_back(std::move(s));
  c.rules.push_back({0.0, "entry", "#222", true});
  if (std::isfinite(f.guard_threshold))
    c.rules.push_back({f.guard_threshold, "threshold " + probability(f.guard_threshold),
                       kPrescriptionColor, false});
  return "<h3>FALL_GUARD at " + escapeHtml(seconds(at)) + " \u2014 " +
         escapeHtml(fallSourceNames(e.sources)) + "</h3>\n" + svgChart(c);
}

}  // namespace

std::string eventsSection(const Recording& rec, const SessionFigures& f) {
  std::string html = "<section id=\"events\">\n<h2>Events</h2>\n";
  if (f.events.empty()) {
    return html +
           "<p>No risk-tier change, no FALL_GUARD entry and no mark in this session.</p>\n"
           "</section>\n";
  }
  html +=
      "<div class=\"scroll\"><table>\n<tr><th class=\"num\">time</th><th>what</th>"
      "<th class=\"num\">P(fall)</th><th>sources (\u00b1" +
      escapeHtml(seconds(kSourceWindowS)) + ")</th></tr>\n";
  for (const auto& e : f.events)
    html += eventRow(e, f);
  html += "</table></div>\n";
  std::size_t charts = 0, entries = 0;
  for (const auto& e : f.events) {
    if (!e.fall_guard_entry) continue;
    ++entries;
    if (charts < kMaxEntryCharts) html += entryChart(rec, f, e, ++charts);
  }
  if (entries > charts)
    html += "<p class=\"quiet\">P(fall) is drawn for the first " + std::to_string(charts) +
            " of the " + std::to_string(entries) + " FALL_GUARD entries.</p>\n";
  html +=
      "<p class=\"quiet\">Sources: what the fall trigger saw \u2014 fall predicted (the fall "
      "model), lag (the patient behind the walker), speed gap, lean (the chest's tilt).</p>\n";
  return html + "</section>\n";
}

std::string learningSection(const SessionFigures& f) {
  std::string html = "<section id=\"learning\">\n<h2>Learning (ACTIVE training)</h2>\n";
  if (f.repetitions.empty())
    return html + "<p>No ACTIVE training in this session.</p>\n</section>\n";
  Chart c;
  c.id = "learning";
  c.title = "Tracking error per ACTIVE repetition";
  c.x_label = "repetition";
  c.y_label = "RMS error (m)";
  c.x_counts = true;
  c.y_min = 0.0;
  c.y_max = 0.01;
  c.height = 300;
  ChartSeries s{"RMS tracking error", kWalkerColor, {}, {}, false, true};
  for (const auto& r : f.repetitions) {
    s.x.push_back(r.number);
    s.y.push_back(r.rms_error_m);
  }
  c.series.push_back(std::move(s));
  html += svgChart(c);
  html +=
      "<div class=\"scroll\"><table>\n<tr><th class=\"num\">repetition</th><th "
      "class=\"num\">start</th><th class=\"num\">length</th><th class=\"num\">RMS error</th>"
      "<th>learned</th></tr>\n";
  for (const auto& r : f.repetitions)
    html += "<tr><td class=\"num\">" + std::to_string(r.number) + "</td><td class=\"num\">" +
            escapeHtml(seconds(r.t0_s - f.start_s)) + "</td><td class=\"num\">" +
            escapeHtml(duration(r.t1_s - r.t0_s)) + "</td><td class=\"num\">" +
            escapeHtml(metres(r.rms_error_m)) + "</td><td>" +
            (r.learned ? "yes" : "no (abandoned)") + "</td></tr>\n";
  html +=
      "</table></div>\n<p class=\"quiet\">The error is the distance between where the "
      "prescription was and where the walker was, as a root mean square over the "
      "repetition: a falling line is the learning at work.</p>\n</section>\n";
  return html;
}

}  // namespace walker::app::report
