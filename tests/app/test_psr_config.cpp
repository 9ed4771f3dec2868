// [psr]: the defaults are the library's, bad values are refused by name; the CSV column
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

// The configuration's defaults (the shipped file, test_config_table.cpp) are what the library
// uses by itself at 100 Hz.
TEST(PsrConfig, TheDefaultsAreTheLibrarysAt100Hz) {
  const PsrConfig d;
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
