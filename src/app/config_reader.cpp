#include "walker/app/config_reader.hpp"

#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>

namespace walker::app {

namespace {
std::string rangeText(const Range& r) {
  std::ostringstream s;
  if (std::isfinite(r.min)) s << (r.min_inclusive ? ">= " : "> ") << r.min;
  if (std::isfinite(r.min) && std::isfinite(r.max)) s << " and ";
  if (std::isfinite(r.max)) s << (r.max_inclusive ? "<= " : "< ") << r.max;
  return s.str();
}

bool inRange(double v, const Range& r) {
  const bool lo = r.min_inclusive ? v >= r.min : v > r.min;
  const bool hi = r.max_inclusive ? v <= r.max : v < r.max;
  return lo && hi;
}

std::string where(const toml::node& n) {
  const auto& src = n.source();
  std::ostringstream s;
  if (src.begin.line > 0) s << " (line " << src.begin.line << ")";
  return s.str();
}
}  // namespace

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

void ConfigReader::number(std::string_view key, double& out, const Range& range) {
  const toml::node* n = find(key);
  if (n == nullptr) return;
  double v = 0.0;
  if (!readNumber(*n, key, v)) return;
  if (!inRange(v, range)) {
    std::ostringstream s;
    s << key << ": must be " << rangeText(range) << ", got " << v << where(*n);
    fail(s.str());
    return;
  }
  out = v;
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

namespace {
template <int N>
bool readVector(ConfigReader& r, const toml::node& n, std::string_view key,
                Eigen::Matrix<double, N, 1>& out,
                const std::function<bool(const toml::node&, double&)>& num) {
  const toml::array* a = n.as_array();
  if (a == nullptr || static_cast<int>(a->size()) != N) {
    r.fail(std::string(key) + ": must be an array of " + std::to_string(N) + " numbers" + where(n));
    return false;
  }
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) {
    if (!num((*a)[static_cast<std::size_t>(i)], v[i])) return false;
  }
  out = v;
  return true;
}
}  // namespace

void ConfigReader::vec2(std::string_view key, Vec2& out) {
  const toml::node* n = find(key);
  if (n == nullptr) return;
  readVector<2>(*this, *n, key, out,
                [&](const toml::node& e, double& d) { return readNumber(e, key, d); });
}

void ConfigReader::vec3(std::string_view key, Vec3& out) {
  const toml::node* n = find(key);
  if (n == nullptr) return;
  readVector<3>(*this, *n, key, out,
                [&](const toml::node& e, double& d) { return readNumber(e, key, d); });
}

void ConfigReader::vec3List(std::string_view key, std::vector<Vec3>& out) {
  const toml::node* n = find(key);
  if (n == nullptr) return;
  const toml::array* a = n->as_array();
  if (a == nullptr) {
    fail(std::string(key) + ": must be an array of [x, y, theta] arrays" + where(*n));
    return;
  }
  std::vector<Vec3> list;
  for (const auto& e : *a) {
    Vec3 v;
    if (!readVector<3>(*this, e, key, v,
                       [&](const toml::node& x, double& d) { return readNumber(x, key, d); }))
      return;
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

void ConfigReader::fail(const std::string& message) {
  errors_.push_back(message);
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
  if (errors_.empty()) return;
  std::string msg = source_ + ": invalid configuration";
  for (const auto& e : errors_)
    msg += "\n  " + e;
  throw ConfigError(msg);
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
