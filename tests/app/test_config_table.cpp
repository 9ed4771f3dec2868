// The configuration table: the committed config/walkerd.toml is what the table generates and
// loads back to the built-in defaults, key by key; every key's type and range is enforced by
// name; diffConfig sees a change of any key and no other. Every test walks the whole table, so
// a key added to it is checked here without a line of this file changing.
#include "walker/app/config_table.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>

#include "config_error.hpp"

namespace walker::app {
namespace {

const std::string kShipped = std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml";

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// The problems of a document with the overrides `assignments` applied ("accepted" if none).
std::string errorOf(const std::vector<std::string>& assignments) {
  toml::table t;
  for (const auto& a : assignments)
    applyOverride(t, a);
  try {
    readConfig(t, "t.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

std::string number(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

/// A value of `key`'s type with every number equal to `v`, as TOML text.
std::string valueOfType(const ConfigKey& key, double v) {
  const std::string n = number(v);
  return std::visit(
      [&](const auto& f) -> std::string {
        using T = std::decay_t<decltype(f.read(WalkerConfig{}))>;
        if constexpr (std::is_same_v<T, Vec2>) return "[" + n + ", " + n + "]";
        if constexpr (std::is_same_v<T, Vec3>) return "[" + n + ", " + n + ", " + n + "]";
        if constexpr (std::is_same_v<T, std::vector<Vec3>>)
          return "[[" + n + ", " + n + ", " + n + "]]";
        if constexpr (std::is_same_v<T, std::vector<int>>) return "[" + n + "]";
        return n;
      },
      key.field);
}

bool isList(const ConfigKey& k) {
  return std::holds_alternative<ConfigField<Vec2>>(k.field) ||
         std::holds_alternative<ConfigField<Vec3>>(k.field) ||
         std::holds_alternative<ConfigField<std::vector<Vec3>>>(k.field) ||
         std::holds_alternative<ConfigField<std::vector<int>>>(k.field);
}

TEST(ConfigTable, TheShippedFileIsExactlyWhatTheTableGenerates) {
  const std::string shipped = readFile(kShipped);
  const std::string generated = defaultConfigText();
  if (shipped == generated) return;
  std::istringstream a(shipped), b(generated);
  std::string la, lb;
  int line = 0;
  while (std::getline(a, la) && std::getline(b, lb) && la == lb)
    ++line;
  FAIL() << "config/walkerd.toml differs from the table at line " << line + 1
         << ":\n  file:  " << la << "\n  table: " << lb
         << "\nregenerate it: build/bin/walkerctl config defaults > config/walkerd.toml";
}

TEST(ConfigTable, LoadingTheShippedFileGivesEveryBuiltInDefault) {
  const WalkerConfig shipped = loadConfig(kShipped);
  WalkerConfig defaults;
  resolveConfigPaths(defaults, kShipped);  // relative paths: from config/, as the file's are
  for (const auto& c : diffConfig(shipped, defaults))
    ADD_FAILURE() << c.key << ": the file gives " << c.from << ", the default is " << c.to;
  // and what readConfig derives (the plant's body) is derived the same way from both
  const WalkerConfig read_defaults = readConfig(toml::table{}, kShipped);
  EXPECT_TRUE(diffConfig(read_defaults, defaults).empty());
  EXPECT_EQ(shipped.sim.plant.body.cog_offset_m, read_defaults.sim.plant.body.cog_offset_m);
  EXPECT_EQ(shipped.sim.plant.body.robot_mass_kg, read_defaults.sim.plant.body.robot_mass_kg);
}

TEST(ConfigTable, EveryKeyIsWrittenInTheShippedFileExceptAliases) {
  const toml::table shipped = loadTomlFile(kShipped);
  std::size_t written = 0;
  for (const auto& k : configTable().keys) {
    const bool present = shipped.at_path(k.name).node() != nullptr;
    EXPECT_EQ(present, k.alias_of.empty()) << k.name;
    written += present ? 1 : 0;
  }
  EXPECT_GT(written, 200U);  // the whole configuration, not a part of it
}

TEST(ConfigTable, TheGeneratedFileKeepsToOneHundredColumns) {
  std::istringstream in(defaultConfigText());
  int n = 0;
  for (std::string line; std::getline(in, line);) {
    ++n;
    std::size_t columns = 0;  // code points: "§" is one column
    for (const char ch : line)
      columns += (static_cast<unsigned char>(ch) & 0xC0U) != 0x80U ? 1 : 0;
    EXPECT_LE(columns, 100U) << "line " << n << ": " << line;
  }
}

TEST(ConfigTable, EveryBoundIsEnforcedNamingTheKey) {
  int checked = 0;
  for (const auto& k : configTable().keys) {
    if (!k.range.bounded()) continue;
    const std::string name = k.name + (isList(k) ? "[0]" : "");
    std::vector<double> outside;
    if (std::isfinite(k.range.min)) {
      outside.push_back(k.range.min - 1.0);
      if (!k.range.min_inclusive) outside.push_back(k.range.min);
    }
    if (std::isfinite(k.range.max)) {
      outside.push_back(k.range.max + 1.0);
      if (!k.range.max_inclusive) outside.push_back(k.range.max);
    }
    for (const double v : outside) {
      const std::string e = errorOf({k.name + "=" + valueOfType(k, v)});
      EXPECT_NE(e.find(name + ": must be"), std::string::npos) << k.name << " = " << v << ": " << e;
      ++checked;
    }
  }
  EXPECT_GT(checked, 150);
}

TEST(ConfigTable, EveryKeyRefusesAValueOfAnotherType) {
  for (const auto& k : configTable().keys) {
    const bool text = std::holds_alternative<ConfigField<std::string>>(k.field) ||
                      std::holds_alternative<ConfigField<bool>>(k.field) ||
                      std::holds_alternative<ConfigField<std::vector<std::string>>>(k.field);
    const std::string e = errorOf({k.name + "=" + (text ? "1" : "\"fast\"")});
    EXPECT_NE(e.find(k.name + ": must be"), std::string::npos) << e;
  }
}

TEST(ConfigTable, EveryNumberRefusesNonFiniteValues) {
  for (const auto& k : configTable().keys) {
    if (!std::holds_alternative<ConfigField<double>>(k.field)) continue;
    for (const char* v : {"nan", "inf", "-inf"}) {
      const std::string e = errorOf({k.name + "=" + v});
      EXPECT_NE(e.find(k.name + ": must be a finite number"), std::string::npos) << e;
    }
  }
}

TEST(ConfigTable, StringsRefuseValuesOutsideTheirSetAndEmptyWhereRequired) {
  int checked = 0;
  for (const auto& k : configTable().keys) {
    if (!k.allowed.empty()) {
      const std::string e = errorOf({k.name + "=\"no-such-choice\""});
      EXPECT_NE(e.find(k.name + ": must be one of " + k.allowed.front()), std::string::npos) << e;
      ++checked;
    } else if (k.non_empty) {
      const std::string e = errorOf({k.name + "=\"\""});
      EXPECT_NE(e.find(k.name + ": must not be empty"), std::string::npos) << e;
      ++checked;
    }
  }
  EXPECT_GE(checked, 10);
}

TEST(ConfigTable, UnknownKeysAreRefusedInEverySection) {
  for (const auto& s : configTable().sections) {
    const std::string e = errorOf({s.name + ".no_such_key=1"});
    EXPECT_NE(e.find(s.name + ".no_such_key: unknown key"), std::string::npos) << e;
  }
}

/// A change of each key's value that its type allows (validity does not matter to a diff).
void change(const ConfigKey& k, WalkerConfig& c) {
  std::visit(
      [&](const auto& f) {
        auto& v = f.get(c);
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) {
          v = !v;
        } else if constexpr (std::is_same_v<T, std::string>) {
          v += "x";
        } else if constexpr (std::is_same_v<T, Vec2> || std::is_same_v<T, Vec3>) {
          v[0] += 1.0;
        } else if constexpr (std::is_same_v<T, std::vector<Vec3>>) {
          v.push_back(Vec3::Zero());
        } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
          v.push_back("10.0.0.1");
        } else if constexpr (std::is_same_v<T, std::vector<int>>) {
          v.push_back(1);
        } else {
          v += 1;
        }
      },
      k.field);
}

TEST(ConfigTable, DiffConfigSeesAChangeOfAnyKeyAndOfNoOther) {
  const WalkerConfig a;
  for (const auto& k : configTable().keys) {
    if (!k.alias_of.empty()) continue;
    WalkerConfig b = a;
    change(k, b);
    const std::vector<ConfigChange> d = diffConfig(a, b);
    ASSERT_EQ(d.size(), 1U) << k.name << (d.empty() ? "" : " also changes " + d.front().key);
    EXPECT_EQ(d[0].key, k.name);
    EXPECT_EQ(d[0].from, formatConfigValue(k, a));
    EXPECT_EQ(d[0].to, formatConfigValue(k, b));
    EXPECT_NE(d[0].from, d[0].to);
    EXPECT_EQ(d[0].reloadable, k.reloadable);
  }
}

TEST(ConfigTable, DiffOfTwoDocumentsSaysWhatTheDaemonCanReload) {
  const toml::table running = parseToml("[supervisor]\nimu_timeout_s = 0.1\n", "a");
  const toml::table edited = parseToml(
      "[supervisor]\nimu_timeout_s = 0.25\n[daemon]\nlog_level = \"debug\"\n"
      "[hal.imu]\ndevice = \"/dev/ttyUSB1\"\n",
      "b");
  const std::vector<ConfigChange> d = diffConfig(running, edited);
  ASSERT_EQ(d.size(), 3U);
  EXPECT_EQ(d[0].key, "hal.imu.device");  // table order
  EXPECT_FALSE(d[0].reloadable);
  EXPECT_EQ(d[0].from, "\"/dev/ttyUSB0\"");
  EXPECT_EQ(d[1].key, "supervisor.imu_timeout_s");
  EXPECT_EQ(d[1].from, "0.1");
  EXPECT_EQ(d[1].to, "0.25");
  EXPECT_TRUE(d[1].reloadable);
  EXPECT_EQ(d[2].key, "daemon.log_level");
  EXPECT_TRUE(d[2].reloadable);
  EXPECT_TRUE(diffConfig(running, parseToml("", "c")).empty());  // the default, given or not
  EXPECT_THROW(diffConfig(running, parseToml("[loop]\nrate_hz = 3\n", "d")), ConfigError);
}

TEST(ConfigTable, NumbersAreWrittenSoThatTheyReadBackBitForBit) {
  const ConfigKey& k = *configTable().find("robot.cog_direction_rad");
  for (const double v : {0.1 + 0.2, -0.1, 1e-300, 5e-324, 1.7976931348623157e308, 1e16, 1e15,
                         123456789012345680.0, 0.7853981633974483, -2.5e-5, 100.0}) {
    WalkerConfig c;
    std::get<ConfigField<double>>(k.field).get(c) = v;
    const std::string text = formatConfigValue(k, c);
    toml::table t;
    applyOverride(t, k.name + "=" + text);
    const WalkerConfig back = readConfig(t, "t");
    EXPECT_EQ(back.robot.cog_direction_rad, v) << text;
    EXPECT_TRUE(text.find_first_of(".e") != std::string::npos) << text;  // a TOML float
  }
  EXPECT_EQ(formatConfigValue(k, WalkerConfig{}), "0.7853981633974483");
}

TEST(ConfigTable, StringsAreEscapedSoThatTheyReadBack) {
  const ConfigKey& k = *configTable().find("daemon.telemetry_file");
  WalkerConfig c;
  c.daemon.telemetry_file = "a \"quoted\" \\ name\twith\ncontrols";
  toml::table t;
  applyOverride(t, k.name + "=" + formatConfigValue(k, c));
  EXPECT_EQ(readConfig(t, "t").daemon.telemetry_file, c.daemon.telemetry_file);
}

TEST(ConfigTable, AKeyAndItsAliasAreOneSettingGivenOnce) {
  EXPECT_EQ(readConfig(parseToml("[path.line]\nheading_rad = 0.5\n", "t"), "t").path.heading_rad,
            0.5);
  const std::string e =
      test::configErrorOf("[path.ellipse]\nheading_rad = 0.1\n[path.line]\nheading_rad = 0.5\n");
  EXPECT_NE(e.find("path.line.heading_rad: the same setting as path.ellipse.heading_rad"),
            std::string::npos)
      << e;
}

TEST(ConfigTable, TheDaemonSectionsAreReadIntoTheirStructs) {
  const WalkerConfig c = readConfig(
      parseToml("[control]\ntrack_controller = \"tracking\"\n[loop]\noverrun_streak = 7\n"
                "[supervisor]\nimu_timeout_s = 0.5\nstart_mode = \"track\"\nauto_arm = true\n"
                "[join]\nmax_jerk_mps3 = 2.0\n[stop]\ntimeout_s = 5.0\n"
                "[daemon]\nlog_level = \"debug\"\n[daemon.realtime]\ncpu_affinity = [1, 3]\n"
                "fifo_priority = 0\n",
                "t"),
      "t");
  EXPECT_EQ(c.control.track_controller, "tracking");
  EXPECT_EQ(c.loop.overrun_streak, 7);
  EXPECT_EQ(c.supervisor.imu_timeout_s, 0.5);
  EXPECT_EQ(c.supervisor.start_mode, "track");
  EXPECT_TRUE(c.supervisor.auto_arm);
  EXPECT_EQ(c.join.max_jerk_mps3, 2.0);
  EXPECT_EQ(c.stop.timeout_s, 5.0);
  EXPECT_EQ(c.daemon.log_level, "debug");
  EXPECT_EQ(c.daemon.realtime.cpu_affinity, (std::vector<int>{1, 3}));
  EXPECT_EQ(c.daemon.realtime.fifo_priority, 0);
  EXPECT_NE(test::configErrorOf("[daemon.realtime]\ncpu_affinity = [1, \"x\"]\n")
                .find("daemon.realtime.cpu_affinity[1]: must be an integer in [0, 1023]"),
            std::string::npos);
}

TEST(ConfigTable, ErrorsListEveryProblemOnItsOwn) {
  try {
    readConfig(parseToml("[robot]\nrobot_mass_kg = -1.0\n[loop]\nrate_hz = 7\n", "t"), "t");
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    ASSERT_GE(e.problems().size(), 2U);
    EXPECT_EQ(e.problems()[0], "robot.robot_mass_kg: must be > 0, got -1 (line 2)");
    EXPECT_EQ(e.problems()[1], "loop.rate_hz: must be >= 50 and <= 1000, got 7 (line 4)");
  }
}

}  // namespace
}  // namespace walker::app
