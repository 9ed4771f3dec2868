#include "walker/app/fall_config.hpp"

#include <filesystem>
#include <sstream>

#include "walker/app/config_table.hpp"

namespace walker::app {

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
}

}  // namespace walker::app
