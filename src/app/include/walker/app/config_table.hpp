#pragma once
// The configuration table: every key of walkerd.toml described once — dotted name, type, the
// field of WalkerConfig it fills, range or allowed values, unit, one-line documentation, and
// whether the daemon can apply a change without a restart (in the spirit of ROS 2's
// generate_parameter_library). From it follow the reader (readConfigKeys), the documented
// default file (defaultConfigText, committed as config/walkerd.toml and kept byte-identical by
// a test), the comparison of two configurations (diffConfig, used on SIGHUP) and the tests that
// walk every key. A key's default is the initialiser of its struct member: written once, there.
//
// Where a rule needs two keys (control_horizon <= prediction_horizon, a rate dividing another),
// the section's reader checks it after the table (walker_config.cpp and the section files).
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "walker/app/config_reader.hpp"
#include "walker/app/walker_config.hpp"

namespace walker::app {

/// Where a key's value lives in a WalkerConfig: one accessor for writing, one for reading.
template <class T>
struct ConfigField {
  std::function<T&(WalkerConfig&)> get;
  std::function<const T&(const WalkerConfig&)> read;
};

/// The value types of walkerd.toml: number, integer, non-negative 64-bit integer, boolean,
/// string, [x, y], [x, y, z], list of [x, y, z], list of strings, list of integers.
using ConfigFieldRef =
    std::variant<ConfigField<double>, ConfigField<int>, ConfigField<std::uint64_t>,
                 ConfigField<bool>, ConfigField<std::string>, ConfigField<Vec2>, ConfigField<Vec3>,
                 ConfigField<std::vector<Vec3>>, ConfigField<std::vector<std::string>>,
                 ConfigField<std::vector<int>>>;

struct ConfigKey {
  std::string name;  // dotted: "robot.robot_mass_kg"
  ConfigFieldRef field;
  Range range;                       // numbers, integers, and every element of vectors and lists
  std::vector<std::string> allowed;  // strings: the accepted values (empty: any)
  bool non_empty = false;            // strings: "" is refused
  bool path = false;  // strings: a file or folder; relative = from the configuration file's folder
  std::string unit;
  std::string doc;          // the comment beside the key; further lines continue it
  std::string note;         // a comment block written above the key
  bool reloadable = false;  // SIGHUP applies a change; any other key needs a restart
  std::string alias_of;     // another name of that key's setting: read, never written

  std::string section() const;  // "robot"
  std::string leaf() const;     // "robot_mass_kg"
};

/// A [table] of the file, with the comment block above its header and the note beside it.
struct ConfigSection {
  std::string name;
  std::string doc;
  std::string note;
};

struct ConfigTable {
  std::vector<ConfigSection> sections;  // in file order
  std::vector<ConfigKey> keys;          // in file order; each section's keys together
  const ConfigKey* find(std::string_view name) const;
  const ConfigSection* section(std::string_view name) const;
};

/// The table of every key (built once, on first use).
const ConfigTable& configTable();

/// Reads every key of the table whose name starts with `prefix` ("" = all, "fall." = [fall])
/// into `c`, through `r` (type, finiteness and range errors named by key). Aliases: a key and
/// its alias may not both be given.
void readConfigKeys(ConfigReader& r, WalkerConfig& c, std::string_view prefix = "");
/// Every path key's relative value taken from the folder of `config_path` (one rule for all of
/// them: the file's folder, never the working directory of whoever started the program).
void resolveConfigPaths(WalkerConfig& c, const std::string& config_path);

/// The value of `key` in `c` as TOML text ("58.0", "[0.0, 0.25, 0.0]", "\"ellipse\"").
std::string formatConfigValue(const ConfigKey& key, const WalkerConfig& c);

/// config/walkerd.toml: every key at its default, with its section, documentation, unit and
/// range; `walkerctl config defaults` prints it.
std::string defaultConfigText();

/// One key whose value differs between two configurations.
struct ConfigChange {
  std::string key;
  std::string from;  // TOML text of the value in the first configuration
  std::string to;    // ... and in the second
  bool reloadable = false;
};

/// Every key (aliases aside) whose value differs, in table order.
std::vector<ConfigChange> diffConfig(const WalkerConfig& a, const WalkerConfig& b);
/// The same for two documents, each read and validated first (ConfigError if either is bad).
std::vector<ConfigChange> diffConfig(const toml::table& a, const toml::table& b);

}  // namespace walker::app
