// The [mpc] section: the shipped file equals the built-in defaults, bad values are refused by
// name, and the "paper" scenario raises the speed limit to the paper's pace.
#include <gtest/gtest.h>

#include <string>

#include "walker/app/scenario.hpp"
#include "walker/app/walker_config.hpp"

namespace walker::app {
namespace {

const std::string kShipped = std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml";

std::string errorOf(const std::string& toml_text) {
  try {
    readConfig(parseToml(toml_text, "test.toml"), "test.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(MpcConfig, ShippedFileEqualsTheBuiltInDefaults) {
  const control::MpcParams shipped = loadConfig(kShipped).mpc;
  const control::MpcParams defaults;
  EXPECT_EQ(shipped.prediction_horizon, defaults.prediction_horizon);
  EXPECT_EQ(shipped.control_horizon, defaults.control_horizon);
  EXPECT_EQ(shipped.velocity_weight, defaults.velocity_weight);
  EXPECT_EQ(shipped.force_rate_weight, defaults.force_rate_weight);
  EXPECT_EQ(shipped.slack_weight, defaults.slack_weight);
  EXPECT_EQ(shipped.max_slack, defaults.max_slack);
  EXPECT_EQ(shipped.max_velocity, defaults.max_velocity);
  EXPECT_EQ(shipped.kp, defaults.kp);
  EXPECT_EQ(shipped.max_iterations, defaults.max_iterations);
  EXPECT_EQ(shipped.warm_start, defaults.warm_start);
  EXPECT_EQ(readConfig(toml::table{}, "<defaults>").mpc.slack_weight, defaults.slack_weight);
}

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

TEST(MpcConfig, PaperScenarioRaisesTheSpeedLimitToThePapersPace) {
  const ScenarioDefinition& paper = findScenario("paper");
  const WalkerConfig c = loadConfig(kShipped, paper.overrides);
  EXPECT_GE(c.mpc.max_velocity.x(), 2.0);  // the path asks up to 2 m/s along x
  EXPECT_GE(c.mpc.max_velocity.y(), 1.0);
}

TEST(MpcConfig, MpcIsASelectableController) {
  const WalkerConfig c = loadConfig(kShipped);
  const model::RobotModel model(c.robot);
  EXPECT_STREQ(makeController("mpc", model, c)->name(), "mpc");
}

}  // namespace
}  // namespace walker::app
