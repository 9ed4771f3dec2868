// [hal] and [walkersim]: the shipped file equals the built-in defaults, and bad values are
// refused naming the key.
#include "walker/app/hal_config.hpp"

#include <gtest/gtest.h>

#include <string>

#include "config_error.hpp"
#include "walker/app/walker_config.hpp"

namespace walker::app {
namespace {

std::string errorOf(const std::string& toml_text) {
  return test::configErrorOf(toml_text);
}

TEST(HalConfig, ShippedFileEqualsTheBuiltInDefaults) {
  const WalkerConfig s = loadConfig(std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml");
  const WalkerConfig d = readConfig(toml::table{}, "<defaults>");
  const HalConfig& a = s.hal;
  const HalConfig& b = d.hal;
  EXPECT_EQ(a.imu.device, b.imu.device);
  EXPECT_EQ(a.imu.baud, b.imu.baud);
  EXPECT_EQ(a.imu.rate_hz, b.imu.rate_hz);
  EXPECT_EQ(a.imu.require_angle, b.imu.require_angle);
  EXPECT_EQ(a.imu.reopen_min_s, b.imu.reopen_min_s);
  EXPECT_EQ(a.imu.reopen_max_s, b.imu.reopen_max_s);
  EXPECT_EQ(a.udp.bind, b.udp.bind);
  EXPECT_EQ(a.udp.allow, b.udp.allow);
  EXPECT_EQ(a.udp.hmac_key_file, b.udp.hmac_key_file);
  EXPECT_EQ(a.udp.restart_after_s, b.udp.restart_after_s);
  EXPECT_EQ(a.can.transport, b.can.transport);
  EXPECT_EQ(a.can.interface, b.can.interface);
  EXPECT_EQ(a.can.device, b.can.device);
  EXPECT_EQ(a.can.baud, b.can.baud);
  EXPECT_EQ(a.can.bitrate, b.can.bitrate);
  EXPECT_EQ(a.can.slcan_replies, b.can.slcan_replies);
  EXPECT_EQ(a.can.reopen_min_s, b.can.reopen_min_s);
  EXPECT_EQ(a.can.reopen_max_s, b.can.reopen_max_s);
  const WalkersimConfig& w = s.walkersim;
  const WalkersimConfig& v = d.walkersim;
  EXPECT_EQ(w.imu_link, v.imu_link);
  EXPECT_EQ(w.can_link, v.can_link);
  EXPECT_EQ(w.udp_target, v.udp_target);
  EXPECT_EQ(w.hmac_key_file, v.hmac_key_file);
  EXPECT_EQ(w.devices.imu_time_packets, v.devices.imu_time_packets);
  EXPECT_EQ(w.devices.drive_feedback_rate_hz, v.devices.drive_feedback_rate_hz);
  EXPECT_EQ(w.devices.drive_status_rate_hz, v.devices.drive_status_rate_hz);
  EXPECT_EQ(w.devices.drive_timeout_s, v.devices.drive_timeout_s);
  EXPECT_EQ(w.devices.fault_seed, v.devices.fault_seed);
  const sim::WireFaults& f = w.devices.faults;
  const sim::WireFaults& g = v.devices.faults;
  EXPECT_EQ(f.imu_garbage_probability, g.imu_garbage_probability);
  EXPECT_EQ(f.imu_drop_probability, g.imu_drop_probability);
  EXPECT_EQ(f.imu_stall_period_s, g.imu_stall_period_s);
  EXPECT_EQ(f.imu_stall_s, g.imu_stall_s);
  EXPECT_EQ(f.udp_loss_probability, g.udp_loss_probability);
  EXPECT_EQ(f.udp_duplicate_probability, g.udp_duplicate_probability);
  EXPECT_EQ(f.udp_reorder_probability, g.udp_reorder_probability);
  EXPECT_EQ(f.can_error_probability, g.can_error_probability);
}

TEST(HalConfig, BadValuesAreRefusedNamingTheKey) {
  EXPECT_NE(errorOf("[hal.imu]\nbaud = 12345\n").find("hal.imu.baud: 12345 is not a baud rate"),
            std::string::npos);
  EXPECT_NE(errorOf("[hal.udp]\nbind = \"localhost\"\n").find("hal.udp.bind: must be an IPv4"),
            std::string::npos);
  EXPECT_NE(errorOf("[hal.udp]\nallow = [\"10.0.0.300\"]\n").find("hal.udp.allow: \"10.0.0.300\""),
            std::string::npos);
  EXPECT_NE(
      errorOf("[hal.udp]\nallow = [1, 2]\n").find("hal.udp.allow: must be an array of strings"),
      std::string::npos);
  EXPECT_NE(errorOf("[hal.can]\ntransport = \"usb\"\n").find("hal.can.transport: must be one of"),
            std::string::npos);
  EXPECT_NE(
      errorOf("[hal.can]\nbitrate = 83300\n").find("hal.can.bitrate: 83300 has no SLCAN code"),
      std::string::npos);
  EXPECT_NE(errorOf("[hal.imu]\nreopen_min_s = 2.0\nreopen_max_s = 1.0\n")
                .find("hal.imu.reopen_max_s: must be >= hal.imu.reopen_min_s"),
            std::string::npos);
  EXPECT_NE(errorOf("[walkersim.faults]\nimu_stall_period_s = 1.0\nimu_stall_s = 2.0\n")
                .find("walkersim.faults.imu_stall_s"),
            std::string::npos);
  EXPECT_NE(errorOf("[walkersim]\nudp_target = \"x:1\"\n").find("walkersim.udp_target"),
            std::string::npos);
  EXPECT_NE(errorOf("[hal.imu]\ndevcie = \"/dev/x\"\n").find("hal.imu.devcie: unknown key"),
            std::string::npos);
}

TEST(HalConfig, AMissingKeyFileIsAConfigErrorNamingIt) {
  EXPECT_EQ(loadAuthenticator(""), nullptr);
  try {
    loadAuthenticator("/nonexistent/udp.key");
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/udp.key: cannot read HMAC key file"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace walker::app
