#include "walker/app/config_reader.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace walker::app {

namespace {
std::string where(const toml::node& n) {
  const auto& src = n.source();
  std::ostringstream s;
  if (src.begin.line > 0) s << " (line " << src.begin.line << ")";
  return s.str();
}

std::string joinProblems(const std::string& source, const std::vector<std::string>& problems) {
  std::string msg = source + ": invalid configuration";
  for (const auto& p : problems)
    msg += "\n  " + p;
  return msg;
}
}  // namespace

ConfigError::ConfigError(const std::string& source, std::vector<std::string> problems)
    : std::runtime_error(joinProblems(source, problems)), problems_(std::move(problems)) {}

bool Range::contains(double v) const noexcept {
  const bool lo = min_inclusive ? v >= min : v > min;
  const bool hi = max_inclusive ? v <= max : v < max;
  return lo && hi;
}

bool Range::bounded() const noexcept {
  return std::isfinite(min) || std::isfinite(max);
}

std::string Range::text() const {
  std::ostringstream s;
  if (std::isfinite(min)) s << (min_inclusive ? ">= " : "> ") << min;
  if (std::isfinite(min) && std::isfinite(max)) s << " and ";
  if (std::isfinite(max)) s << (max_inclusive ? "<= " : "< ") << max;
  return s.str();
}

ConfigReader::ConfigReader(const toml::table& root, std::string source)
    : root_(root), source_(std::move(source)) {}

const toml::node* ConfigReader::find(std::string_view key) {
  const toml::node* n = root_.at_path(key).node();
  if (n != nullptr) used_.insert(std::string(key));
  return n;
}

bool ConfigReader::has(std::string_view key) const {
  return root_.at_path(key).node() != nullptr;
}

bool ConfigReader::readNumber(const toml::node& n, std::string_view key, double& out) {
  if (auto i = n.value_exact<std::int64_t>()) {
    out = static_cast<double>(*i);
    return true;
  }
  if (auto d = n.value_exact<double>()) {
    if (!std::isfinite(*d)) {
      fail(std::string(key) + ": must be a finite number, got " + std::to_string(*d) + where(n));
      return false;
    }
    out = *d;
    return true;
  }
  fail(std::string(key) + ": must be a number" + where(n));
  return false;
}

bool ConfigReader::readInRange(const toml::node& n, std::string_view key, const Range& range,
                               double& out) {
  double v = 0.0;
  if (!readNumber(n, key, v)) return false;
  if (!range.contains(v)) {
    std::ostringstream s;
    s << key << ": must be " << range.text() << ", got " << v << where(n);
    fail(s.str());
    return false;
  }
  out = v;
  return true;
}

void ConfigReader::number(std::string_view key, double& out, const Range& range) {
  const toml::node* n = find(key);
  if (n != nullptr) readInRange(*n, key, range, out);
}

void ConfigReader::integer(std::string_view key, int& out, long min, long max) {
  const toml::node* n = find(key);
  if (n == nullptr) return;
  auto v = n->value_exact<std::int64_t>();
  if (!v) {
    fail(std::string(key) + ": must be an integer" + where(*n));
    return;
  }
  if (*v < min || *v > max) {
    std::ostringstream s;
    s << key << ": must be in [" << min << ", " << max << "], got " << *v << where(*n);
    fail(s.str());
    return;
  }
  out = static_cast<int>(*v);
}

void ConfigReader::unsignedInteger(std::string_view key, std::uint64_t& out) {
  const toml::node* n = find(key);
  if (n == nullptr) return;
  auto v = n->value_exact<std::int64_t>();
  if (!v || *v < 0) {
    fail(std::string(key) + ": must be a non-negative integer" + where(*n));
    return;
  }
  out = static_cast<std::uint64_t>(*v);
}

void ConfigReader::boolean(std::string_view key, bool& out) {
  const toml::node* n = find(key);
  if (n == nullptr) return;
  auto v = n->value_exact<bool>();
  if (!v) {
    fail(std::string(key) + ": must be true or false" + where(*n));
    return;
  }
  out = *v;
}

void ConfigReader::string(std::string_view key, std::string& out,
                          const std::vector<std::string>& allowed) {
  const toml::node* n = find(key);
  if (n == nullptr) return;
  auto v = n->value_exact<std::string>();
  if (!v) {
    fail(std::string(key) + ": must be a string" + where(*n));
    return;
  }
  if (!allowed.empty()) {
    bool ok = false;
    std::string list;
    for (const auto& a : allowed) {
      ok = ok || a == *v;
      list += (list.empty() ? "" : ", ") + a;
    }
    if (!ok) {
      fail(std::string(key) + ": must be one of " + list + ", got \"" + *v + "\"" + where(*n));
      return;
    }
  }
  out = *v;
}

template <int N>
bool ConfigReader::readVector(const toml::node& n, std::string_view key, const Range& range,
                              Eigen::Matrix<double, N, 1>& out) {
  const toml::array* a = n.as_array();
  if (a == nullptr || static_cast<int>(a->size()) != N) {
    fail(std::string(key) + ": must be an array of " + std::to_string(N) + " numbers" + where(n));
    return false;
  }
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) {
    const std::string element = std::string(key) + "[" + std::to_string(i) + "]";
    if (!readInRange((*a)[static_cast<std::size_t>(i)], element, range, v[i])) return false;
  }
  out = v;
  return true;
}

void ConfigReader::vec2(std::string_view key, Vec2& out, const Range& range) {
  const toml::node* n = find(key);
  if (n != nullptr) readVector<2>(*n, key, range, out);
}

void ConfigReader::vec3(std::string_view key, Vec3& out, const Range& range) {
  const toml::node* n = find(key);
  if (n != nullptr) readVector<3>(*n, key, range, out);
}

void ConfigReader::vec3List(std::string_view key, std::vector<Vec3>& out, const Range& range) {
  const toml::node* n = find(key);
  if (n == nullptr) return;
  const toml::array* a = n->as_array();
  if (a == nullptr) {
    fail(std::string(key) + ": must be an array of [x, y, theta] arrays" + where(*n));
    return;
  }
  std::vector<Vec3> list;
  for (std::size_t i = 0; i < a->size(); ++i) {
    Vec3 v;
    if (!readVector<3>((*a)[i], std::string(key) + "[" + std::to_string(i) + "]", range, v)) return;
    list.push_back(v);
  }
  out = std::move(list);
}

void ConfigReader::stringList(std::string_view key, std::vector<std::string>& out) {
  const toml::node* n = find(key);
  if (n == nullptr) return;
  const toml::array* a = n->as_array();
  std::vector<std::string> list;
  for (std::size_t i = 0; a != nullptr && i < a->size(); ++i) {
    auto v = (*a)[i].value_exact<std::string>();
    if (!v) break;
    list.push_back(*v);
  }
  if (a == nullptr || list.size() != a->size()) {
    fail(std::string(key) + ": must be an array of strings" + where(*n));
    return;
  }
  out = std::move(list);
}

void ConfigReader::integerList(std::string_view key, std::vector<int>& out, long min, long max) {
  const toml::node* n = find(key);
  if (n == nullptr) return;
  const toml::array* a = n->as_array();
  if (a == nullptr) {
    fail(std::string(key) + ": must be an array of integers" + where(*n));
    return;
  }
  std::vector<int> list;
  for (std::size_t i = 0; i < a->size(); ++i) {
    const auto v = (*a)[i].value_exact<std::int64_t>();
    if (!v || *v < min || *v > max) {
      std::ostringstream s;
      s << key << "[" << i << "]: must be an integer in [" << min << ", " << max << "]"
        << where((*a)[i]);
      fail(s.str());
      return;
    }
    list.push_back(static_cast<int>(*v));
  }
  out = std::move(list);
}

void ConfigReader::fail(const std::string& message) {
  errors_.push_back(message);
}

void ConfigReader::crossCheck(const std::string& prefix, const std::string& problem) {
  if (!problem.empty() && !failed(prefix)) fail(prefix + problem);
}

bool ConfigReader::failed(std::string_view key_prefix) const {
  for (const auto& e : errors_)
    if (std::string_view(e).substr(0, key_prefix.size()) == key_prefix) return true;
  return false;
}

void ConfigReader::collectUnknown(const toml::table& t, const std::string& prefix) {
  for (const auto& [k, v] : t) {
    const std::string key =
        prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (used_.count(key) != 0) continue;
    if (const toml::table* sub = v.as_table()) {
      collectUnknown(*sub, key);
    } else {
      fail(key + ": unknown key" + where(v));
    }
  }
}

void ConfigReader::finish() {
  collectUnknown(root_, "");
  if (!errors_.empty()) throw ConfigError(source_, errors_);
}

toml::table parseToml(std::string_view text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << source << ":" << e.source().begin.line << ":" << e.source().begin.column << ": "
      << e.description();
    throw ConfigError(s.str());
  }
}

toml::table loadTomlFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open configuration file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError(path + ": error reading configuration file");
  return parseToml(text.str(), path);
}

namespace {
void mergeInto(toml::table& dst, const toml::table& src) {
  for (const auto& [k, v] : src) {
    if (const toml::table* sub = v.as_table()) {
      toml::node* existing = dst.get(k);
      if (existing != nullptr && existing->is_table()) {
        mergeInto(*existing->as_table(), *sub);
        continue;
      }
    }
    dst.insert_or_assign(k, v);
  }
}
}  // namespace

void applyOverride(toml::table& root, std::string_view assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0)
    throw ConfigError("--set " + std::string(assignment) + ": expected key=value");
  const toml::table patch = parseToml(assignment, "--set " + std::string(assignment));
  mergeInto(root, patch);
}

}  // namespace walker::app
