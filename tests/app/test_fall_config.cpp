// The [fall] section: the shipped mounting, the model path, errors that name the key.
#include "walker/app/fall_config.hpp"

#include <gtest/gtest.h>

#include "walker/app/walker_config.hpp"

namespace walker::app {
namespace {

/// Reads only the [fall] section of `toml_text` and returns the errors ("accepted" if none).
std::string errorOf(const std::string& toml_text) {
  const toml::table root = parseToml(toml_text, "test.toml");
  ConfigReader r(root, "test.toml");
  FallConfig c;
  readFallConfig(r, c);
  try {
    r.finish();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(FallConfig, TheShippedMountingIsTheIdentity) {
  const WalkerConfig shipped = loadConfig(std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml");
  EXPECT_TRUE(shipped.fall.predictorConfig().body_from_sensor.isIdentity());
}

TEST(FallConfig, TheShippedModelIsBesideTheConfiguration) {
  const std::string cfg = std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml";
  EXPECT_EQ(loadConfig(cfg).fall.model_file,
            std::string(WALKER_SOURCE_DIR) + "/config/fall_model.bin");
  EXPECT_EQ(loadConfig(cfg, {"fall.model_file=\"/etc/walkerd/m.bin\""}).fall.model_file,
            "/etc/walkerd/m.bin");
}

TEST(FallConfig, ASisFallStyleMountingGivesItsRotation) {
  const WalkerConfig c =
      readConfig(parseToml("[fall]\naxis_map = \"z -x -y\"\n", "t.toml"), "t.toml");
  EXPECT_TRUE((c.fall.predictorConfig().body_from_sensor * Vec3(0, -1, 0)).isApprox(Vec3(0, 0, 1)));
}

TEST(FallConfig, BadMountingsAndGapsAreRefusedNamingTheKey) {
  EXPECT_NE(errorOf("[fall]\naxis_map = \"x y\"\n").find("fall.axis_map: must be three"),
            std::string::npos);
  EXPECT_NE(errorOf("[fall]\naxis_map = \"x y -z\"\n").find("fall.axis_map: the map mirrors"),
            std::string::npos);
  EXPECT_NE(errorOf("[fall]\naxis_map = \"x q z\"\n").find("fall.axis_map: body y"),
            std::string::npos);
  EXPECT_NE(errorOf("[fall]\nmax_gap_s = 0.0\n").find("fall.max_gap_s"), std::string::npos);
  EXPECT_NE(errorOf("[fall]\nmodel_file = \"\"\n").find("fall.model_file"), std::string::npos);
  EXPECT_NE(errorOf("[fall]\nthreshold = 0.5\n").find("fall.threshold: unknown key"),
            std::string::npos);  // the threshold lives in the model file, chosen on validation
}

}  // namespace
}  // namespace walker::app
