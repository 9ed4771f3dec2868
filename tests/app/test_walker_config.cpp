// Configuration: the shipped file equals the defaults; every bad value is refused by name.
#include "walker/app/walker_config.hpp"

#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

#include "config_error.hpp"
#include "walker/app/config_table.hpp"
#include "walker/app/csv_telemetry.hpp"
#include "walker/app/scenario.hpp"

namespace walker::app {
namespace {

const std::string kShipped = std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml";

std::string errorOf(const std::string& toml_text) {
  return test::configErrorOf(toml_text);
}

/// The telemetry of a short scenario, as CSV text.
std::string telemetryOf(const WalkerConfig& c) {
  std::string rows;
  runScenario(c, kShipped, "x", "tracking", 5.0, "", nullptr,
              [&](const cycle::CycleOutput& out, const sim::TruthRecord&) {
                rows += telemetryCsvRow(out.record) + "\n";
              });
  return rows;
}

// Key by key, config/walkerd.toml equals the defaults (test_config_table.cpp); here the same
// closed loop under both gives the same bytes of telemetry.
TEST(WalkerConfig, ShippedFileAndBuiltInDefaultsRunTheSameClosedLoop) {
  const WalkerConfig shipped = loadConfig(kShipped);
  // The built-in defaults as if read from a file in config/: its paths are taken from there.
  const WalkerConfig defaults = readConfig(toml::table{}, kShipped);
  WalkerConfig sa = shipped, sb = defaults;
  sa.sim.incoordination.enabled = sb.sim.incoordination.enabled = true;
  sa.sim.incoordination.earliest_s = sb.sim.incoordination.earliest_s = 1.0;
  sa.sim.incoordination.latest_s = sb.sim.incoordination.latest_s = 2.0;
  EXPECT_EQ(telemetryOf(sa), telemetryOf(sb));
}

TEST(WalkerConfig, NegativeMassIsRefusedNamingTheKey) {
  EXPECT_NE(errorOf("[robot]\nrobot_mass_kg = -3.0\n").find("robot.robot_mass_kg"),
            std::string::npos);
}

TEST(WalkerConfig, ZeroWheelDistanceIsRefusedNamingTheKey) {
  EXPECT_NE(errorOf("[robot]\nwheel_distance_m = 0.0\n").find("robot.wheel_distance_m"),
            std::string::npos);
}

TEST(WalkerConfig, NonFiniteNumbersAreRefusedNamingTheKey) {
  const std::string e = errorOf("[robot]\ninertia_kgm2 = nan\n[limits]\nmax_force_n = inf\n");
  EXPECT_NE(e.find("robot.inertia_kgm2: must be a finite number"), std::string::npos) << e;
  EXPECT_NE(e.find("limits.max_force_n: must be a finite number"), std::string::npos) << e;
}

TEST(WalkerConfig, UnknownKeysAndSectionsAreRefused) {
  const std::string e = errorOf("[robot]\nmass = 3.0\n[robto]\nx = 1\n");
  EXPECT_NE(e.find("robot.mass: unknown key"), std::string::npos) << e;
  EXPECT_NE(e.find("robto.x: unknown key"), std::string::npos) << e;
}

TEST(WalkerConfig, WrongTypesAndRangesAreRefusedWithTheLine) {
  const std::string e = errorOf("[loop]\nrate_hz = \"fast\"\n[sim]\nbase_rate_hz = 2.5\n");
  EXPECT_NE(e.find("loop.rate_hz: must be a number (line 2)"), std::string::npos) << e;
  EXPECT_NE(e.find("sim.base_rate_hz: must be an integer"), std::string::npos) << e;
  EXPECT_NE(errorOf("[loop]\nrate_hz = 10\n").find("loop.rate_hz: must be >= 50"),
            std::string::npos);
  EXPECT_NE(errorOf("[sim.patient]\nsupport_radius_m = -1\n").find("sim.patient.support_radius_m"),
            std::string::npos);
  EXPECT_NE(errorOf("[path]\nkind = \"spiral\"\n").find("path.kind: must be one of"),
            std::string::npos);
  EXPECT_NE(errorOf("[controller.tracking]\nkp = [1, 2]\n").find("controller.tracking.kp"),
            std::string::npos);
}

TEST(WalkerConfig, AMismatchThatMakesThePlantUnphysicalIsRefused) {
  EXPECT_NE(errorOf("[sim.plant]\ncog_offset_scale = 10.0\n").find("sim.plant.cog_offset_m"),
            std::string::npos);
}

TEST(WalkerConfig, MissingFileAndSyntaxErrorsAreClear) {
  try {
    loadConfig("/nonexistent/walkerd.toml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/walkerd.toml: cannot open"),
              std::string::npos);
  }
  EXPECT_NE(errorOf("[robot\nx=1").find("test.toml:1:"), std::string::npos);
}

TEST(WalkerConfig, OverridesApplyDottedKeys) {
  toml::table t = parseToml("[robot]\nrobot_mass_kg = 50.0\n", "t");
  applyOverride(t, "robot.patient_mass_kg=70.5");
  applyOverride(t, "sim.plant.mass_scale=1.2");
  const WalkerConfig c = readConfig(t, "t");
  EXPECT_EQ(c.robot.robot_mass_kg, 50.0);
  EXPECT_EQ(c.robot.patient_mass_kg, 70.5);
  EXPECT_DOUBLE_EQ(c.sim.plant.body.robot_mass_kg, 60.0);  // mismatch applied to the plant
  EXPECT_THROW(applyOverride(t, "no_equals_sign"), ConfigError);
}

// One rule for every path key (found by another maker's integration: hal.udp.hmac_key_file was
// taken from the working directory, fall.model_file from the file's folder): a relative path, in
// the file or given with --set, is from the configuration file's folder; absolute and empty ones
// are kept.
TEST(WalkerConfig, EveryRelativePathKeyIsTakenFromTheConfigurationsFolder) {
  const ConfigTable& t = configTable();
  std::map<std::string, std::string> sections;  // section → its lines
  std::vector<std::string> overrides;
  std::size_t paths = 0;
  for (const ConfigKey& k : t.keys) {
    if (!k.path || !k.alias_of.empty()) continue;
    ++paths;
    // Half from the file, half from --set.
    const std::string line = k.leaf() + " = \"rel/" + k.leaf() + "\"";
    if (paths % 2 == 0) {
      sections[k.section()] += line + "\n";
    } else {
      overrides.push_back(k.name + "=\"rel/" + k.leaf() + "\"");
    }
  }
  std::string text;
  for (const auto& [section, lines] : sections)
    text += "[" + section + "]\n" + lines;
  toml::table root = parseToml(text, "/srv/walker/etc/walkerd.toml");
  for (const auto& o : overrides)
    applyOverride(root, o);
  const WalkerConfig c = readConfig(root, "/srv/walker/etc/walkerd.toml");
  for (const ConfigKey& k : t.keys) {
    if (!k.path || !k.alias_of.empty()) continue;
    EXPECT_EQ(formatConfigValue(k, c), "\"/srv/walker/etc/rel/" + k.leaf() + "\"") << k.name;
  }
  // Every file, folder, device and socket of the table is a path key.
  for (const char* name :
       {"fall.model_file", "hal.udp.hmac_key_file", "walkersim.hmac_key_file",
        "daemon.telemetry_file", "active.learning_file", "path.csv.file", "daemon.control_socket",
        "daemon.lock_dir", "hal.imu.device", "hal.can.device", "walkersim.imu_link",
        "walkersim.can_link", "daemon.metrics.textfile_dir", "daemon.flight_recorder",
        "daemon.flight_recorder_copy", "daemon.recording.dir", "sim.playback.data"}) {
    ASSERT_NE(t.find(name), nullptr) << name;
    EXPECT_TRUE(t.find(name)->path) << name;
  }
  EXPECT_EQ(paths, 17u);
  // Absolute paths are kept; so is "" (none).
  const WalkerConfig a =
      loadConfig(kShipped, {"hal.udp.hmac_key_file=\"/etc/k\"", "daemon.telemetry_file=\"\""});
  EXPECT_EQ(a.hal.udp.hmac_key_file, "/etc/k");
  EXPECT_EQ(a.daemon.telemetry_file, "");
  // A file in the working directory: its paths stay relative (to that same folder).
  EXPECT_EQ(readConfig(toml::table{}, "walkerd.toml").hal.udp.hmac_key_file, "udp.key");
}

TEST(WalkerConfig, UdpAuthenticationIsRequiredUnlessExplicitlyOff) {
  const WalkerConfig shipped = loadConfig(kShipped);
  EXPECT_EQ(shipped.hal.udp.authentication, "hmac");
  EXPECT_EQ(shipped.hal.udp.hmac_key_file, std::string(WALKER_SOURCE_DIR) + "/config/udp.key");
  EXPECT_NE(errorOf("[hal.udp]\nhmac_key_file = \"\"\n")
                .find("hal.udp.hmac_key_file: required when hal.udp.authentication = \"hmac\""),
            std::string::npos);
  EXPECT_NE(errorOf("[hal.udp]\nauthentication = \"maybe\"\n").find("hal.udp.authentication"),
            std::string::npos);
  EXPECT_EQ(errorOf("[hal.udp]\nauthentication = \"none\"\nhmac_key_file = \"\"\n"), "accepted");
}

TEST(WalkerConfig, RulesThatSpanKeysAreCheckedAfterTheTable) {
  EXPECT_NE(errorOf("[loop]\nrate_hz = 150.0\n")
                .find("loop.rate_hz: must be an integer that divides sim.base_rate_hz"),
            std::string::npos);
  EXPECT_NE(errorOf("[loop]\nrate_hz = 100.5\n").find("loop.rate_hz: must be an integer"),
            std::string::npos);
  EXPECT_NE(errorOf("[sim.sensors]\ncamera_rate_hz = 300.0\n")
                .find("sim.sensors.camera_rate_hz: must be an integer that divides "
                      "sim.base_rate_hz (2000 Hz)"),
            std::string::npos);
  EXPECT_NE(errorOf("[sim]\ncog_offset_min_m = 0.05\ncog_offset_max_m = 0.03\n")
                .find("sim.cog_offset_max_m: must be >= sim.cog_offset_min_m"),
            std::string::npos);
  EXPECT_NE(errorOf("[sim]\nrandomize_cog = true\ncog_offset_max_m = 0.5\n")
                .find("sim.cog_offset_min_m/cog_offset_max_m must satisfy"),
            std::string::npos);
  EXPECT_NE(errorOf("[path]\nkind = \"polyline\"\n[path.polyline]\nwaypoints = [[0, 0, 0]]\n")
                .find("path.polyline.waypoints: a polyline needs at least 2 waypoints"),
            std::string::npos);
  EXPECT_EQ(errorOf("[path]\nkind = \"polyline\"\n[path.polyline]\n"
                    "waypoints = [[0, 0, 0], [1, 0, 0]]\n"),
            "accepted");
  EXPECT_NE(errorOf("[path]\nkind = \"csv\"\n").find("path.csv.file: required"), std::string::npos);
  EXPECT_NE(errorOf("[robot]\ncog_offset_m = 0.4\n").find("robot.cog_offset_m must be"),
            std::string::npos);
  EXPECT_NE(errorOf("[sim.incoordination]\nearliest_s = 50.0\n")
                .find("sim.incoordination.earliest_s and latest_s must satisfy"),
            std::string::npos);
  // A struct's own check is not heard twice for what the table already refused.
  const std::string e = errorOf("[robot]\nrobot_mass_kg = -3.0\n");
  EXPECT_EQ(e.find("robot_mass_kg must be"), std::string::npos) << e;
}

TEST(WalkerConfig, PathKindsBuildTheirPaths) {
  WalkerConfig c = readConfig(toml::table{}, "d");
  EXPECT_NEAR(makePath(c.path)->at(0).pose.x(), 20.0, 1e-12);
  c.path.kind = "line";
  EXPECT_NEAR(makePath(c.path)->duration(), 10.0 / 0.3, 1e-9);
  c.path.kind = "csv";
  c.path.file = "/nonexistent.csv";
  EXPECT_THROW(makePath(c.path), ConfigError);
}

// [mpc] (issue 3): bad values named, the paper scenario's speed limit.
TEST(MpcConfig, BadValuesAreRefusedNamingTheKey) {
  EXPECT_NE(errorOf("[mpc]\nprediction_horizon = 61\n").find("mpc.prediction_horizon"),
            std::string::npos);
  EXPECT_NE(errorOf("[mpc]\nprediction_horizon = 8\ncontrol_horizon = 9\n")
                .find("mpc.control_horizon must be in [1, min(prediction_horizon"),
            std::string::npos);
  EXPECT_NE(errorOf("[mpc]\nmax_velocity = [1.0, 0.0, 1.0]\n").find("mpc.max_velocity"),
            std::string::npos);
  EXPECT_NE(errorOf("[mpc]\nslack_weight = -1.0\n").find("mpc.slack_weight"), std::string::npos);
  EXPECT_NE(errorOf("[mpc]\nhorizon = 3\n").find("mpc.horizon: unknown key"), std::string::npos);
}

// [plausibility] (issue 22): each bad value named; the pose bound never below the walker's own
// speed limit.
TEST(PlausibilityConfig, BadValuesAndABoundBelowTheSpeedLimitAreRefusedNamingTheKey) {
  EXPECT_NE(errorOf("[plausibility]\npose_margin_m = -0.1\n").find("plausibility.pose_margin_m"),
            std::string::npos);
  EXPECT_NE(errorOf("[plausibility]\ndrive_disagreement_s = 0.0\n")
                .find("plausibility.drive_disagreement_s"),
            std::string::npos);
  EXPECT_NE(errorOf("[plausibility]\npose_max_speed_mps = 0.5\n")
                .find("plausibility.pose_max_speed_mps: 0.500000 m/s is below mpc.max_velocity "
                      "(1.000000 m/s): the walker's own motion would be refused as a jump"),
            std::string::npos);
  EXPECT_NE(errorOf("[plausibility]\npose_max_rate_rps = 0.9\n")
                .find("plausibility.pose_max_rate_rps: 0.900000 rad/s is below mpc.max_velocity's"),
            std::string::npos);
  // At the limit is allowed.
  EXPECT_EQ(errorOf("[plausibility]\npose_max_speed_mps = 1.0\npose_max_rate_rps = 1.0\n"),
            "accepted");
}

TEST(MpcConfig, PaperScenarioRaisesTheSpeedLimitToThePapersPace) {
  const ScenarioDefinition& paper = findScenario("paper");
  const WalkerConfig c = loadConfig(kShipped, paper.overrides);
  EXPECT_GE(c.mpc.max_velocity.x(), 2.0);  // the path asks up to 2 m/s along x
  EXPECT_GE(c.mpc.max_velocity.y(), 1.0);
}

TEST(MpcConfig, MpcIsASelectableController) {
  EXPECT_NO_THROW(checkControllerName("mpc"));
  EXPECT_THROW(checkControllerName("pid"), ConfigError);
  EXPECT_EQ(sessionOptionsFor("mpc").cycle.track_controller, "mpc");
}

}  // namespace
}  // namespace walker::app
