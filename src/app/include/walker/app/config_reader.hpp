#pragma once
// Reads a TOML document into typed values with errors that name the key: a wrong type, a
// non-finite number, an out-of-range value or an unknown key ("robot.mass_kg: unknown key") are
// all collected, and finish() throws one ConfigError listing every problem. Nothing is started
// on a bad configuration (SPEC §10). Which keys exist, with which type and range, is the
// configuration table's business (config_table.hpp); this reader only checks one value.
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_set>
#include <vector>

#include <toml++/toml.h>

#include "walker/model/types.hpp"

namespace walker::app {

class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& what) : std::runtime_error(what) {}
  /// "SOURCE: invalid configuration" and one line per problem; problems() lists them alone.
  ConfigError(const std::string& source, std::vector<std::string> problems);
  /// Each problem, naming its key ("robot.robot_mass_kg: must be > 0, got -3 (line 2)"); for
  /// an error that is not a list of problems (a syntax error, a missing file), what() alone.
  const std::vector<std::string>& problems() const noexcept { return problems_; }

 private:
  std::vector<std::string> problems_;
};

struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_inclusive = true;
  bool max_inclusive = true;
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), false, true}; }
  static Range nonNegative() { return {0.0, std::numeric_limits<double>::infinity(), true, true}; }
  static Range closed(double lo, double hi) { return {lo, hi, true, true}; }
  static Range leftOpen(double lo, double hi) { return {lo, hi, false, true}; }  // (lo, hi]
  bool contains(double v) const noexcept;
  bool bounded() const noexcept;
  /// ">= 0 and <= 1", "> 0", "" when unbounded.
  std::string text() const;
};

class ConfigReader {
 public:
  /// `source` names the document in messages (a file path, "<defaults>").
  /// `root` must outlive the reader (its source positions are quoted in messages).
  ConfigReader(const toml::table& root, std::string source);

  // Each reader leaves `out` unchanged when the key is absent. Keys are dotted paths.
  void number(std::string_view key, double& out, const Range& range = {});
  void integer(std::string_view key, int& out, long min, long max);
  void unsignedInteger(std::string_view key, std::uint64_t& out);
  void boolean(std::string_view key, bool& out);
  void string(std::string_view key, std::string& out, const std::vector<std::string>& allowed = {});
  /// Vectors and lists check `range` on every element ("mpc.max_velocity[1]: must be > 0").
  void vec2(std::string_view key, Vec2& out, const Range& range = {});
  void vec3(std::string_view key, Vec3& out, const Range& range = {});
  /// An array of [x, y, θ] triples.
  void vec3List(std::string_view key, std::vector<Vec3>& out, const Range& range = {});
  /// An array of strings.
  void stringList(std::string_view key, std::vector<std::string>& out);
  /// An array of integers, each in [min, max].
  void integerList(std::string_view key, std::vector<int>& out, long min, long max);
  bool has(std::string_view key) const;

  /// Records a problem found by a later check (a struct's validate()); it starts with the key.
  void fail(const std::string& message);
  /// Whether a problem was recorded for a key starting with `key_prefix` ("robot.").
  bool failed(std::string_view key_prefix) const;
  /// Records `prefix + problem` from a struct's validate(), which guards its constructor in the
  /// library and re-checks the ranges the table has already refused: heard only where nothing
  /// under `prefix` failed, it adds the rules a range cannot state (cog_offset_m <
  /// wheel_distance_m, control_horizon <= prediction_horizon). Empty `problem`: nothing.
  void crossCheck(const std::string& prefix, const std::string& problem);
  /// Throws ConfigError if any problem was found or any key of the document was never read.
  void finish();

 private:
  const toml::node* find(std::string_view key);
  bool readNumber(const toml::node& n, std::string_view key, double& out);
  bool readInRange(const toml::node& n, std::string_view key, const Range& range, double& out);
  template <int N>
  bool readVector(const toml::node& n, std::string_view key, const Range& range,
                  Eigen::Matrix<double, N, 1>& out);
  void collectUnknown(const toml::table& t, const std::string& prefix);

  const toml::table& root_;
  std::string source_;
  std::unordered_set<std::string> used_;
  std::vector<std::string> errors_;
};

/// Parses TOML text; a syntax error becomes a ConfigError with line and column.
toml::table parseToml(std::string_view text, const std::string& source);
/// Reads and parses a file; a missing or unreadable file is a ConfigError naming the path.
toml::table loadTomlFile(const std::string& path);
/// Applies "dotted.key=value" overrides (value in TOML syntax) onto `root`.
void applyOverride(toml::table& root, std::string_view assignment);

}  // namespace walker::app
