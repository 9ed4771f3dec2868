// [psr]: the shipped file equals the defaults, bad values are refused by name; the CSV column
// reader behind `walkerctl psr`.
#include "walker/app/psr_config.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "config_error.hpp"
#include "walker/app/csv_columns.hpp"
#include "walker/app/walker_config.hpp"

namespace walker::app {
namespace {

std::string errorOf(const std::string& toml_text) {
  return test::configErrorOf(toml_text);
}

TEST(PsrConfig, ShippedFileEqualsTheBuiltInDefaults) {
  const PsrConfig s = loadConfig(std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml").psr;
  const PsrConfig d;
  EXPECT_EQ(s.history_s, d.history_s);
  EXPECT_EQ(s.min_history_s, d.min_history_s);
  EXPECT_EQ(s.neighbours, d.neighbours);
  EXPECT_EQ(s.ridge, d.ridge);
  EXPECT_EQ(s.min_rcond, d.min_rcond);
  EXPECT_EQ(s.method, d.method);
  EXPECT_EQ(s.blend_alpha, d.blend_alpha);
  EXPECT_EQ(s.initial_delay_s, d.initial_delay_s);
  EXPECT_EQ(s.initial_dimension, d.initial_dimension);
  EXPECT_EQ(s.max_delay_s, d.max_delay_s);
  EXPECT_EQ(s.max_dimension, d.max_dimension);
  EXPECT_EQ(s.mi_bins, d.mi_bins);
  EXPECT_EQ(s.minimum_half_window_s, d.minimum_half_window_s);
  EXPECT_EQ(s.minimum_drop, d.minimum_drop);
  EXPECT_EQ(s.entropy_bins, d.entropy_bins);
  EXPECT_EQ(s.entropy_epsilon, d.entropy_epsilon);
  EXPECT_EQ(s.estimation_window_s, d.estimation_window_s);
  EXPECT_EQ(s.first_estimate_s, d.first_estimate_s);
  EXPECT_EQ(s.reestimate_period_s, d.reestimate_period_s);
  EXPECT_EQ(s.baseline_trend_s, d.baseline_trend_s);
  // And the library defaults are what the configuration turns into at 100 Hz.
  const predict::PsrOptions o = psrOptions(d, 100.0);
  const predict::PsrOptions lib;
  EXPECT_EQ(o.history_samples, lib.history_samples);
  EXPECT_EQ(o.min_history_samples, lib.min_history_samples);
  EXPECT_EQ(o.fit.neighbours, lib.fit.neighbours);
  EXPECT_EQ(o.blend_alpha, lib.blend_alpha);
  const predict::EmbeddingOptions e = embeddingOptions(d, 100.0);
  const predict::EmbeddingOptions elib;
  EXPECT_EQ(e.max_delay, elib.max_delay);
  EXPECT_EQ(e.minimum_half_window, elib.minimum_half_window);
  EXPECT_EQ(e.entropy_epsilon, elib.entropy_epsilon);
}

TEST(PsrConfig, BadValuesAreRefusedNamingTheKey) {
  EXPECT_NE(errorOf("[psr]\nneighbours = 2\n").find("psr.neighbours"), std::string::npos);
  EXPECT_NE(errorOf("[psr]\nmethod = \"magic\"\n").find("psr.method: must be one of"),
            std::string::npos);
  EXPECT_NE(errorOf("[psr]\nblend_alpha = 1.0\n").find("psr.blend_alpha"), std::string::npos);
  EXPECT_NE(errorOf("[psr]\nmi_bins = 1\n").find("psr.mi_bins"), std::string::npos);
  EXPECT_NE(errorOf("[psr]\nmin_history_s = 5.0\n").find("psr.min_history_s"), std::string::npos);
  EXPECT_NE(errorOf("[psr]\ninitial_delay_s = 3.0\n").find("psr.initial_delay_s"),
            std::string::npos);
  EXPECT_NE(errorOf("[psr]\nentropy_epsilon = nan\n").find("psr.entropy_epsilon"),
            std::string::npos);
  EXPECT_NE(errorOf("[psr]\nhorizon = 3\n").find("psr.horizon: unknown key"), std::string::npos);
}

TEST(PsrConfig, WalkForwardHorizonsAreEveryTenthOfASecond) {
  const predict::WalkForwardOptions o = walkForwardOptions(PsrConfig{}, 100.0, 0.3);
  EXPECT_EQ(o.horizon, 30);
  EXPECT_EQ(o.report_steps, (std::vector<int>{10, 20, 30}));
  EXPECT_EQ(walkForwardOptions(PsrConfig{}, 100.0, 0.25).report_steps,
            (std::vector<int>{10, 20, 25}));
  EXPECT_THROW(walkForwardOptions(PsrConfig{}, 100.0, 1.0), ConfigError);  // 100 > 64 steps
}

TEST(CsvColumns, ReadsNamedColumnsAndNamesWhatIsMissing) {
  const std::string path = ::testing::TempDir() + "/cols.csv";
  {
    std::ofstream f(path);
    f << "t_s,a,b\n0,1.5,nan\n0.01, 2.5 ,\n";
  }
  const auto c = readCsvColumns(path, {"a", "b", "a"});
  ASSERT_EQ(c.at("a").size(), 2u);
  EXPECT_EQ(c.at("a")[1], 2.5);
  EXPECT_TRUE(std::isnan(c.at("b")[0]));
  EXPECT_TRUE(std::isnan(c.at("b")[1]));  // an empty cell is a missing value
  try {
    readCsvColumns(path, {"imu_gq"});
    FAIL();
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find("no column \"imu_gq\" (columns: t_s, a, b)"),
              std::string::npos)
        << e.what();
  }
  {
    std::ofstream f(path);
    f << "a\n1\nfast\n";
  }
  try {
    readCsvColumns(path, {"a"});
    FAIL();
  } catch (const CsvError& e) {
    EXPECT_NE(std::string(e.what()).find(":3: column \"a\": not a number: \"fast\""),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(readCsvColumns("/nonexistent.csv", {"a"}), CsvError);
}

}  // namespace
}  // namespace walker::app
