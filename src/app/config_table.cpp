#include "walker/app/config_table.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "config_table_builder.hpp"

namespace walker::app {

namespace table {

KeyRef& KeyRef::range(const Range& r) {
  key().range = r;
  return *this;
}

KeyRef& KeyRef::oneOf(std::vector<std::string> values) {
  key().allowed = std::move(values);
  return *this;
}

KeyRef& KeyRef::nonEmpty() {
  key().non_empty = true;
  return *this;
}

KeyRef& KeyRef::path() {
  if (!std::holds_alternative<ConfigField<std::string>>(key().field))
    throw std::logic_error("config key " + key().name + ": only a string can be a path");
  key().path = true;
  return *this;
}

KeyRef& KeyRef::unit(std::string u) {
  key().unit = std::move(u);
  return *this;
}

KeyRef& KeyRef::doc(std::string d) {
  key().doc = std::move(d);
  return *this;
}

KeyRef& KeyRef::note(std::string n) {
  key().note = std::move(n);
  return *this;
}

KeyRef& KeyRef::reloadable() {
  key().reloadable = true;
  return *this;
}

void Builder::section(std::string name, std::string doc, std::string note) {
  current_ = name;
  t_.sections.push_back({std::move(name), std::move(doc), std::move(note)});
}

}  // namespace table

std::string ConfigKey::section() const {
  return name.substr(0, name.rfind('.'));
}

std::string ConfigKey::leaf() const {
  return name.substr(name.rfind('.') + 1);
}

const ConfigKey* ConfigTable::find(std::string_view name) const {
  for (const auto& k : keys)
    if (k.name == name) return &k;
  return nullptr;
}

const ConfigSection* ConfigTable::section(std::string_view name) const {
  for (const auto& s : sections)
    if (s.name == name) return &s;
  return nullptr;
}

namespace {

/// Refuses a table that could not be written as one TOML document or read unambiguously: a
/// programming error, found by the first test that touches the configuration.
void checkTable(const ConfigTable& t) {
  std::string last_section;
  std::vector<std::string> closed;
  for (const auto& k : t.keys) {
    const auto fail = [&](const std::string& why) {
      throw std::logic_error("configuration table: " + k.name + ": " + why);
    };
    if (t.section(k.section()) == nullptr)
      fail("its section was not opened with Builder::section()");
    if (k.section() != last_section) {
      for (const auto& c : closed)
        if (c == k.section()) fail("its section's keys are not together");
      closed.push_back(last_section);
      last_section = k.section();
    }
    for (const auto& other : t.keys)
      if (&other != &k && other.name == k.name) fail("declared twice");
    if (!k.alias_of.empty() && t.find(k.alias_of) == nullptr) fail("alias of an unknown key");
  }
}

ConfigTable buildTable() {
  ConfigTable t;
  table::Builder b(t);
  table::addModelKeys(b);
  table::addSimKeys(b);
  table::addActiveKeys(b);
  table::addHalKeys(b);
  table::addDaemonKeys(b);
  checkTable(t);
  return t;
}

long lowerBound(const Range& r) {
  return std::isfinite(r.min) ? static_cast<long>(std::ceil(r.min))
                              : std::numeric_limits<int>::min();
}

long upperBound(const Range& r) {
  return std::isfinite(r.max) ? static_cast<long>(std::floor(r.max))
                              : std::numeric_limits<int>::max();
}

/// Vectors and lists: the key's range holds for each element.
bool perElement(const ConfigKey& k) {
  return std::holds_alternative<ConfigField<Vec2>>(k.field) ||
         std::holds_alternative<ConfigField<Vec3>>(k.field) ||
         std::holds_alternative<ConfigField<std::vector<Vec3>>>(k.field) ||
         std::holds_alternative<ConfigField<std::vector<int>>>(k.field);
}

void readKey(ConfigReader& r, const ConfigKey& k, WalkerConfig& c) {
  const auto& n = k.name;
  std::visit(
      [&](const auto& f) {
        using T = std::decay_t<decltype(f.get(c))>;
        T& v = f.get(c);
        if constexpr (std::is_same_v<T, double>) {
          r.number(n, v, k.range);
        } else if constexpr (std::is_same_v<T, int>) {
          r.integer(n, v, lowerBound(k.range), upperBound(k.range));
        } else if constexpr (std::is_same_v<T, std::uint64_t>) {
          r.unsignedInteger(n, v);
        } else if constexpr (std::is_same_v<T, bool>) {
          r.boolean(n, v);
        } else if constexpr (std::is_same_v<T, std::string>) {
          std::string s = v;
          r.string(n, s, k.allowed);
          if (k.non_empty && s.empty() && r.has(n))
            r.fail(n + ": must not be empty");
          else
            v = s;
        } else if constexpr (std::is_same_v<T, Vec2>) {
          r.vec2(n, v, k.range);
        } else if constexpr (std::is_same_v<T, Vec3>) {
          r.vec3(n, v, k.range);
        } else if constexpr (std::is_same_v<T, std::vector<Vec3>>) {
          r.vec3List(n, v, k.range);
        } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
          r.stringList(n, v);
        } else {
          static_assert(std::is_same_v<T, std::vector<int>>);
          r.integerList(n, v, lowerBound(k.range), upperBound(k.range));
        }
      },
      k.field);
}

// --- TOML text of a value --------------------------------------------------------------------

/// The shortest text that reads back as the same double, as TOML wants a float (with a fraction
/// or an exponent) and in the form Python's repr() gives: "58.0", "1e-06",
/// "0.00017453292519943296".
std::string formatDouble(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific);
  if (res.ec != std::errc{}) throw std::logic_error("formatDouble: to_chars failed");
  const std::string sci(buf, res.ptr);  // "-d.ddde±XX"
  const auto e = sci.find('e');
  const bool negative = sci[0] == '-';
  std::string digits = sci.substr(negative ? 1 : 0, e - (negative ? 1 : 0));
  digits.erase(std::remove(digits.begin(), digits.end(), '.'), digits.end());
  const int exponent = std::atoi(sci.c_str() + e + 1);
  std::string out = negative ? "-" : "";
  if (exponent < -4 || exponent >= 16) {
    out += digits.substr(0, 1);
    if (digits.size() > 1) out += "." + digits.substr(1);
    const int a = std::abs(exponent);
    out += std::string(exponent < 0 ? "e-" : "e+") + (a < 10 ? "0" : "") + std::to_string(a);
  } else if (exponent < 0) {
    out += "0." + std::string(static_cast<std::size_t>(-exponent - 1), '0') + digits;
  } else {
    const auto whole = static_cast<std::size_t>(exponent) + 1;
    if (digits.size() <= whole) {
      out += digits + std::string(whole - digits.size(), '0') + ".0";
    } else {
      out += digits.substr(0, whole) + "." + digits.substr(whole);
    }
  }
  return out;
}

std::string formatString(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (u < 0x20 || u == 0x7F) {
      char esc[8];
      std::snprintf(esc, sizeof esc, "\\u%04X", u);
      out += esc;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

template <class Vector>
std::string formatVector(const Vector& v) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i)
    out += (i == 0 ? "" : ", ") + formatDouble(v[i]);
  return out + "]";
}

template <class T, class Format>
std::string formatList(const std::vector<T>& list, Format format) {
  std::string out = "[";
  for (std::size_t i = 0; i < list.size(); ++i)
    out += (i == 0 ? "" : ", ") + format(list[i]);
  return out + "]";
}

template <class T>
std::string formatValue(const T& v) {
  if constexpr (std::is_same_v<T, double>) {
    return formatDouble(v);
  } else if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_integral_v<T>) {
    return std::to_string(v);
  } else if constexpr (std::is_same_v<T, std::string>) {
    return formatString(v);
  } else if constexpr (std::is_same_v<T, Vec2> || std::is_same_v<T, Vec3>) {
    return formatVector(v);
  } else {
    return formatList(v, [](const auto& e) { return formatValue(e); });
  }
}

// --- the documented default file -------------------------------------------------------------

constexpr std::size_t kCommentColumn = 28;
constexpr std::size_t kLineLimit = 100;

const char* const kPreamble =
    "# walkerd configuration. Every key is optional: an absent key takes the default shown here.\n"
    "# GENERATED from the configuration table (src/app/config_keys_*.cpp) by\n"
    "# `walkerctl config defaults`; tests/app/test_config_table.cpp keeps this file identical to\n"
    "# it, so edit the table, not this file. Unknown keys, wrong types, non-finite numbers and\n"
    "# out-of-range values are refused at start, with a message naming the key; `walkerctl config\n"
    "# check FILE` says the same without starting anything. Units are in the key names; each\n"
    "# comment ends with [unit; range; allowed values; reloadable] where the table has them\n"
    "# (reloadable: the daemon applies a change on SIGHUP; any other change needs a restart).\n"
    "# Paths ([path]): a relative one, in this file or given with --set, is taken from this\n"
    "# file's folder (/etc/walkerd for the installed service), never from the working directory.\n";

std::string rangeNote(const ConfigKey& k) {
  if (!k.range.bounded()) return {};
  const bool integral = std::holds_alternative<ConfigField<int>>(k.field) ||
                        std::holds_alternative<ConfigField<std::vector<int>>>(k.field);
  std::string r =
      integral ? std::to_string(lowerBound(k.range)) + " to " + std::to_string(upperBound(k.range))
               : k.range.text();
  return perElement(k) ? "each " + r : r;
}

std::string annotation(const ConfigKey& k, const ConfigTable& t) {
  std::vector<std::string> parts;
  if (!k.unit.empty()) parts.push_back(k.unit);
  if (auto r = rangeNote(k); !r.empty()) parts.push_back(r);
  if (!k.allowed.empty()) {
    std::string a;
    for (const auto& v : k.allowed)
      a += (a.empty() ? "" : " | ") + v;
    parts.push_back(a);
  }
  if (k.path) parts.emplace_back("path");
  if (k.non_empty) parts.emplace_back("not empty");
  for (const auto& other : t.keys)
    if (other.alias_of == k.name) parts.push_back("also read as " + other.name);
  if (k.reloadable) parts.emplace_back("reloadable");
  std::string out;
  for (const auto& p : parts)
    out += (out.empty() ? "" : "; ") + p;
  return out.empty() ? out : "[" + out + "]";
}

/// Appends `paragraph` to `lines`, broken at spaces so that no line passes kLineLimit; the
/// first line's text starts at column `first`, the others at `next`.
void wrapInto(std::vector<std::string>& lines, const std::string& paragraph, std::size_t first,
              std::size_t next) {
  std::istringstream words(paragraph);
  std::string line;
  std::size_t start = first;
  for (std::string word; words >> word;) {
    if (line.empty()) {
      line = word;
    } else if (start + line.size() + 1 + word.size() <= kLineLimit) {
      line += " " + word;
    } else {
      lines.push_back(line);
      line = word;
      start = next;
    }
  }
  lines.push_back(line);
}

/// `head` followed by the comment `text` at the comment column (wrapped, continued below at the
/// same column), then `note`: on the last line where it fits, else on a line of its own.
void commentedLine(std::ostringstream& out, const std::string& head, const std::string& text,
                   const std::string& note) {
  const std::size_t first = std::max(head.size() + 2, kCommentColumn) + 2;
  const std::size_t next = kCommentColumn + 2;
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string paragraph; std::getline(in, paragraph);)
    wrapInto(lines, paragraph, lines.empty() ? first : next, next);
  if (!note.empty()) {
    const std::size_t start = lines.size() == 1 ? first : next;
    const bool fits = !lines.empty() && start + lines.back().size() + 1 + note.size() <= kLineLimit;
    if (fits)
      lines.back() += " " + note;
    else
      lines.push_back(note);
  }
  out << head;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::size_t at = i == 0 ? head.size() : 0;
    const std::size_t pad = at + 2 > kCommentColumn ? 2 : kCommentColumn - at;
    out << std::string(pad, ' ') << "# " << lines[i] << "\n";
  }
  if (lines.empty()) out << "\n";
}

/// `text` as a block of "# " lines; each of its lines is a paragraph, wrapped to kLineLimit.
void commentBlock(std::ostringstream& out, const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string paragraph; std::getline(in, paragraph);)
    wrapInto(lines, paragraph, 2, 2);
  for (const auto& l : lines)
    out << (l.empty() ? "#" : "# " + l) << "\n";
}

}  // namespace

const ConfigTable& configTable() {
  static const ConfigTable t = buildTable();
  return t;
}

void readConfigKeys(ConfigReader& r, WalkerConfig& c, std::string_view prefix) {
  const ConfigTable& t = configTable();
  for (const auto& k : t.keys) {
    if (std::string_view(k.name).substr(0, prefix.size()) != prefix) continue;
    if (!k.alias_of.empty() && r.has(k.name) && r.has(k.alias_of))
      r.fail(k.name + ": the same setting as " + k.alias_of + "; give only one of them");
    readKey(r, k, c);
  }
}

void resolveConfigPaths(WalkerConfig& c, const std::string& config_path) {
  const std::filesystem::path folder = std::filesystem::path(config_path).parent_path();
  if (folder.empty()) return;  // a file in the working directory, or no file at all
  for (const auto& k : configTable().keys) {
    if (!k.path || !k.alias_of.empty()) continue;
    std::string& v = std::get<ConfigField<std::string>>(k.field).get(c);
    if (!v.empty() && std::filesystem::path(v).is_relative()) v = (folder / v).string();
  }
}

std::string formatConfigValue(const ConfigKey& key, const WalkerConfig& c) {
  return std::visit([&](const auto& f) { return formatValue(f.read(c)); }, key.field);
}

std::string defaultConfigText() {
  const ConfigTable& t = configTable();
  const WalkerConfig defaults;
  std::ostringstream out;
  out << kPreamble;
  std::string current;
  for (const auto& k : t.keys) {
    if (!k.alias_of.empty()) continue;
    if (k.section() != current) {
      current = k.section();
      const ConfigSection& s = *t.section(current);
      out << "\n";
      commentBlock(out, s.doc);
      commentedLine(out, "[" + s.name + "]", s.note, "");
    }
    commentBlock(out, k.note);
    commentedLine(out, k.leaf() + " = " + formatConfigValue(k, defaults), k.doc, annotation(k, t));
  }
  return out.str();
}

std::vector<ConfigChange> diffConfig(const WalkerConfig& a, const WalkerConfig& b) {
  std::vector<ConfigChange> changes;
  for (const auto& k : configTable().keys) {
    if (!k.alias_of.empty()) continue;
    const bool same = std::visit(
        [&](const auto& f) { return static_cast<bool>(f.read(a) == f.read(b)); }, k.field);
    if (!same)
      changes.push_back({k.name, formatConfigValue(k, a), formatConfigValue(k, b), k.reloadable});
  }
  return changes;
}

std::vector<ConfigChange> diffConfig(const toml::table& a, const toml::table& b) {
  return diffConfig(readConfig(a, "<first>"), readConfig(b, "<second>"));
}

}  // namespace walker::app
