#include "report_text.hpp"

#include <cmath>
#include <cstdio>

namespace walker::app::report {

namespace {
constexpr const char* kNotAvailable = "\u2013";  // en dash
}  // namespace

std::string escapeHtml(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string number(double value, int decimals) {
  if (!std::isfinite(value)) return kNotAvailable;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  std::string s = buf;
  if (s.starts_with("-") && s.find_first_not_of("-0.") == std::string::npos)
    s.erase(0, 1);  // "-0.0"
  return s;
}

std::string metres(double m) {
  if (!std::isfinite(m)) return kNotAvailable;
  const double a = std::abs(m);
  return number(m, a < 0.01 ? 4 : a < 0.1 ? 3 : a < 1.0 ? 2 : 1) + " m";
}

std::string metresPerSecond(double v) {
  if (!std::isfinite(v)) return kNotAvailable;
  return number(v, 2) + " m/s";
}

std::string newtons(double f) {
  if (!std::isfinite(f)) return kNotAvailable;
  return number(f, 1) + " N";
}

std::string seconds(double t) {
  if (!std::isfinite(t)) return kNotAvailable;
  return number(t, 1) + " s";
}

std::string duration(double t) {
  if (!std::isfinite(t) || t < 0.0) return kNotAvailable;
  const auto total = static_cast<long long>(std::llround(t));
  char buf[64];
  if (total < 60) {
    std::snprintf(buf, sizeof buf, "%lld s", total);
  } else if (total < 3600) {
    std::snprintf(buf, sizeof buf, "%lld min %02lld s", total / 60, total % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%lld h %02lld min", total / 3600, (total % 3600) / 60);
  }
  return buf;
}

std::string probability(double p) {
  return number(p, 2);
}

std::string utcTime(const std::string& iso) {
  // YYYY-MM-DDTHH:MM at its start and a Z at its end: the minute is what a session needs.
  const bool iso_utc = iso.size() >= 17 && iso[4] == '-' && iso[7] == '-' && iso[10] == 'T' &&
                       iso[13] == ':' && iso.back() == 'Z';
  if (!iso_utc) return iso;
  return iso.substr(0, 10) + " " + iso.substr(11, 5) + " UTC";
}

}  // namespace walker::app::report
