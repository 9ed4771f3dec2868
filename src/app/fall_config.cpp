#include "walker/app/fall_config.hpp"

#include <filesystem>
#include <sstream>

#include "walker/app/config_table.hpp"

namespace walker::app {

namespace {
/// As the configuration file would write it: 0.6, not 0.600000.
std::string number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

predict::FallPredictorConfig FallConfig::predictorConfig() const {
  predict::FallPredictorConfig p;
  p.body_from_sensor = predict::bodyFromSensor(axes, mount_rpy_rad);
  p.max_gap_s = max_gap_s;
  return p;
}

void readFallConfig(ConfigReader& r, FallConfig& c) {
  WalkerConfig all;
  all.fall = c;
  readConfigKeys(r, all, "fall.");
  c = all.fall;
  checkFallConfig(r, c);
}

void checkFallConfig(ConfigReader& r, FallConfig& c) {
  std::istringstream in(c.axis_map);
  std::array<std::string, 3> entries;
  std::string extra;
  if (!(in >> entries[0] >> entries[1] >> entries[2]) || (in >> extra)) {
    r.fail("fall.axis_map: must be three sensor axes such as \"x y z\" or \"z -x -y\", got \"" +
           c.axis_map + "\"");
    return;
  }
  if (auto e = c.axes.parse(entries); !e.empty()) r.fail("fall.axis_map: " + e);
  if (c.guard_threshold > 0.0 && c.caution_threshold > 0.0 &&
      !(c.caution_threshold < c.guard_threshold))
    r.fail("fall.caution_threshold (" + number(c.caution_threshold) +
           ") must be below fall.guard_threshold (" + number(c.guard_threshold) +
           "): CAUTION comes before FALL_GUARD");
}

namespace {
/// The point with its threshold replaced; the release threshold keeps the file's ratio.
void setThreshold(predict::FallAlarmParams& p, double threshold) {
  if (threshold <= 0.0) return;
  p.release_threshold *= threshold / p.threshold;
  p.threshold = threshold;
}
}  // namespace

void applyFallThresholds(const FallConfig& c, predict::FallModel& model) {
  setThreshold(model.guard, c.guard_threshold);
  setThreshold(model.caution, c.caution_threshold);
  if (!(model.caution.threshold < model.guard.threshold)) {
    auto named = [](const char* key, double configured, double value) {
      return std::string(key) + " (" + number(value) +
             (configured > 0.0 ? "" : ", the model file's") + ")";
    };
    throw ConfigError(
        named("fall.caution_threshold", c.caution_threshold, model.caution.threshold) +
        " must be below " +
        named("fall.guard_threshold", c.guard_threshold, model.guard.threshold) +
        ": CAUTION comes before FALL_GUARD");
  }
}

}  // namespace walker::app
