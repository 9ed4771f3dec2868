#pragma once
// The session report's sections (session_report.hpp lists them), each a <section> element, and
// what they share. Times on the page are seconds from the recording's first cycle: on a walker
// the loop clock is CLOCK_MONOTONIC, hours since the machine booted, which means nothing to the
// therapist. Internal to walker_app.
#include <string>
#include <string_view>
#include <vector>

#include "walker/app/session_report.hpp"

namespace walker::app::report {

// Colours: the walker blue, the patient orange, the prescription grey; FALL_GUARD red.
inline constexpr const char* kWalkerColor = "#1f5fa8";
inline constexpr const char* kPatientColor = "#d9730d";
inline constexpr const char* kPrescriptionColor = "#6b6b6b";
inline constexpr const char* kFallGuardColor = "#c62828";

/// Every cycle's time on the page's clock (t_s − the first cycle's).
std::vector<double> pageTimes(const Recording& rec, const SessionFigures& f);
/// Every cycle's value of field `name` (NaN where absent).
std::vector<double> columnValues(const Recording& rec, std::string_view name);
/// |(x, y)| of two fields, cycle by cycle.
std::vector<double> magnitudes(const Recording& rec, std::string_view x, std::string_view y);

std::string summarySection(const SessionFigures& f);
std::string pathSection(const Recording& rec, const SessionFigures& f);
std::string speedSection(const Recording& rec, const SessionFigures& f);
std::string eventsSection(const Recording& rec, const SessionFigures& f);
std::string forcesSection(const Recording& rec, const SessionFigures& f);
std::string learningSection(const SessionFigures& f);

}  // namespace walker::app::report
