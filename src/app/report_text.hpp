#pragma once
// Text for the session report's page (session_report.hpp): HTML escaping and numbers written for
// the therapist who reads them — a unit after each, as few digits as the figure is worth, and "–"
// for what the recording does not have (a value that is not finite is never printed as "nan").
// Internal to walker_app.
#include <string>
#include <string_view>

namespace walker::app::report {

/// `text` with & < > " ' replaced by their entities: safe in element content and in attribute
/// values alike (walker and patient ids, event texts and file names come from outside).
std::string escapeHtml(std::string_view text);

/// `value` with `decimals` digits after the point ("0.50"), "–" when not finite.
std::string number(double value, int decimals);
std::string metres(double m);  // "10.0 m", "0.42 m", "0.042 m", "0.0042 m" (tracking errors)
std::string metresPerSecond(double v);  // "0.50 m/s"
std::string newtons(double f);          // "58.2 N"
std::string seconds(double t);          // a moment on the loop clock: "12.3 s"
std::string duration(double t);         // a length of time: "42 s", "3 min 05 s", "1 h 02 min"
std::string probability(double p);      // P(fall): "0.87"
/// An ISO 8601 UTC time ("2026-12-25T05:07:43Z") as "2026-12-25 05:07 UTC"; anything else as it
/// is (a walker's clock that wrote another form is still shown).
std::string utcTime(const std::string& iso);

}  // namespace walker::app::report
