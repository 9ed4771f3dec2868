// The session report's page (session_report.hpp): the head with its style, the reading notes,
// then the sections in the order a therapist reads a session — what, where, how fast, what
// happened, how hard the walker pushed, what was learned.
#include "walker/app/session_report.hpp"

#include <cmath>

#include "cycle_column.hpp"
#include "report_text.hpp"
#include "session_report_sections.hpp"

namespace walker::app {

namespace report {

namespace {

// Large text and a page as wide as the screen (up to a comfortable line length): a tablet held
// at arm's length beside the walker. The charts scale with the page (svg_chart.hpp).
constexpr const char* kStyle = R"(
body { font: 20px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; color: #1c1c1c;
       margin: 0 auto; padding: 0 1rem 3rem; max-width: 64rem; background: #fff; }
h1 { font-size: 1.6rem; margin: 1.2rem 0 0.4rem; }
h2 { font-size: 1.3rem; margin: 2rem 0 0.6rem; border-bottom: 2px solid #e0e0e0; }
h3 { font-size: 1.05rem; margin: 1rem 0 0.3rem; }
dl.figures { display: grid; grid-template-columns: repeat(auto-fit, minmax(14rem, 1fr));
             gap: 0.6rem 1.2rem; margin: 0; }
dl.figures div { background: #f4f6f9; border-radius: 0.5rem; padding: 0.5rem 0.8rem; }
dl.figures dt { font-size: 0.85rem; color: #555; }
dl.figures dd { margin: 0; font-size: 1.35rem; font-weight: 600; }
table { border-collapse: collapse; width: 100%; font-size: 0.95rem; }
th, td { text-align: left; padding: 0.45rem 0.5rem; border-bottom: 1px solid #e0e0e0;
         vertical-align: top; }
td.num, th.num { text-align: right; white-space: nowrap; }
.scroll { overflow-x: auto; }
svg.chart { width: 100%; height: auto; display: block; margin: 0.4rem 0; }
svg.chart .grid { stroke: #e6e6e6; stroke-width: 1; }
svg.chart .frame { fill: none; stroke: #9e9e9e; stroke-width: 1; }
svg.chart .tick { font-size: 16px; fill: #444; }
svg.chart .axis { font-size: 17px; fill: #222; }
svg.chart .note { font-size: 15px; }
svg.chart .series { fill: none; stroke-width: 2.5; stroke-linejoin: round; }
svg.chart .rule { stroke-width: 2; stroke-dasharray: 6 4; }
.legend { font-size: 0.9rem; margin: 0.2rem 0 0.8rem; }
.legend .key { margin-right: 1.1rem; white-space: nowrap; }
.legend .swatch { display: inline-block; width: 1.6rem; height: 0.35rem; margin: 0 0.4rem 0.2rem 0;
                  vertical-align: middle; }
.legend .swatch.dashed { height: 0; border-top: 0.3rem dashed #6b6b6b; background: none !important; }
.legend .swatch.band { height: 0.9rem; opacity: 1; }
.note { background: #fff4d6; border-left: 0.4rem solid #e0a800; padding: 0.6rem 0.9rem;
        margin: 0.8rem 0; }
.quiet { color: #555; font-size: 0.9rem; }
)";

std::string heading(const SessionFigures& f) {
  std::string title = "Walking session";
  if (!f.patient_id.empty()) title += " \u2014 patient " + f.patient_id;
  if (!f.started_utc.empty()) title += ", " + utcTime(f.started_utc);
  return title;
}

std::string figure(const std::string& name, const std::string& value) {
  return "<div><dt>" + escapeHtml(name) + "</dt><dd>" + escapeHtml(value) + "</dd></div>\n";
}

std::string orUnknown(const std::string& s) {
  return s.empty() ? "\u2013" : s;
}

}  // namespace

std::vector<double> pageTimes(const Recording& rec, const SessionFigures& f) {
  std::vector<double> t = columnValues(rec, "t_s");
  for (double& v : t)
    v -= f.start_s;
  return t;
}

std::vector<double> columnValues(const Recording& rec, std::string_view name) {
  const CycleColumn col(rec, name);
  std::vector<double> values(rec.cycles);
  for (std::size_t i = 0; i < rec.cycles; ++i)
    values[i] = col[i];
  return values;
}

std::vector<double> magnitudes(const Recording& rec, std::string_view x, std::string_view y) {
  const CycleColumn cx(rec, x), cy(rec, y);
  std::vector<double> values(rec.cycles);
  for (std::size_t i = 0; i < rec.cycles; ++i)
    values[i] = std::hypot(cx[i], cy[i]);
  return values;
}

std::string summarySection(const SessionFigures& f) {
  std::string html = "<section id=\"summary\">\n<h1>" + escapeHtml(heading(f)) + "</h1>\n";
  for (const auto& note : f.notes)
    html += "<p class=\"note\">" + escapeHtml(note) + "</p>\n";
  html += "<dl class=\"figures\">\n";
  html += figure("Duration", duration(f.duration_s()));
  html += figure("Walking (TRACK, ACTIVE, FALL_GUARD)", duration(f.moving_s));
  html += figure("Distance walked", metres(f.distance_m));
  html += figure("Mean speed while moving", metresPerSecond(f.mean_speed_mps));
  html += figure("Peak speed", metresPerSecond(f.peak_speed_mps));
  std::size_t entries = 0;
  for (const auto& e : f.events)
    entries += e.fall_guard_entry ? 1 : 0;
  html += figure("FALL_GUARD entries", std::to_string(entries));
  html += figure("Patient", orUnknown(f.patient_id));
  html += figure("Walker", orUnknown(f.walker_id));
  html += figure("Started", orUnknown(utcTime(f.started_utc)));
  html += figure("walkerd version", orUnknown(f.version));
  html +=
      "</dl>\n<p class=\"quiet\">Times on this page are seconds from the recording's start. "
      "The mean speed leaves out the moments the walker stood (below " +
      escapeHtml(metresPerSecond(kMovingSpeedMps)) + ").</p>\n</section>\n";
  return html;
}

}  // namespace report

SessionReport sessionReport(const Recording& rec) {
  SessionReport r;
  r.figures = sessionFigures(rec);
  if (!r.figures.has_session) return r;
  const SessionFigures& f = r.figures;
  std::string& html = r.html;
  html =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>" +
      report::escapeHtml(report::heading(f)) + "</title>\n<style>" + report::kStyle +
      "</style>\n</head>\n<body>\n";
  html += report::summarySection(f);
  html += report::pathSection(rec, f);
  html += report::speedSection(rec, f);
  html += report::eventsSection(rec, f);
  html += report::forcesSection(rec, f);
  html += report::learningSection(f);
  html += "</body>\n</html>\n";
  return r;
}

}  // namespace walker::app
