#pragma once
// The [fall] section of walkerd.toml: which model file, and how the IMU is mounted on the
// patient (axis map, then a mounting rotation) so that the predictor sees body-frame signals.
#include <string>

#include "walker/app/config_reader.hpp"
#include "walker/predict/fall_model.hpp"
#include "walker/predict/fall_predictor.hpp"
#include "walker/predict/imu_mounting.hpp"

namespace walker::app {

struct FallConfig {
  bool enabled = true;
  std::string model_file = "fall_model.bin";  // relative paths: from the configuration's folder
  std::string axis_map = "x y z";             // body x, y, z ← these sensor axes (signed)
  Vec3 mount_rpy_rad = Vec3::Zero();          // then roll, pitch, yaw of the sensor on the body
  double max_gap_s = 0.1;                     // longer IMU dropouts reset the predictor
  // The two tiers' probability thresholds (issue 21); 0: the model file's (chosen on validation
  // by the product rule, docs/fall_predictor.md). The release threshold keeps the file's ratio.
  double guard_threshold = 0.0;
  double caution_threshold = 0.0;

  predict::AxisMap axes;  // parsed from axis_map by checkFallConfig
  predict::FallPredictorConfig predictorConfig() const;
};

/// Reads [fall] through the configuration table, then checkFallConfig().
void readFallConfig(ConfigReader& r, FallConfig& c);
/// Parses axis_map into `axes`; a map that is not three signed axes forming a rotation is a
/// problem of fall.axis_map.
void checkFallConfig(ConfigReader& r, FallConfig& c);
/// The model's operating points with fall.guard_threshold / fall.caution_threshold applied;
/// throws ConfigError naming both keys when CAUTION's would not lie below FALL_GUARD's.
void applyFallThresholds(const FallConfig& c, predict::FallModel& model);

}  // namespace walker::app
