// [hal] and [walkersim]: bad values are refused naming the key (that the shipped file equals
// the built-in defaults is test_config_table.cpp's, for every key).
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

TEST(HalConfig, TheSensorsAddressesAndTheReceiverAreCheckedNamingTheKeys) {
  EXPECT_NE(errorOf("[hal.udp]\ncamera = \"camera.local\"\n")
                .find("hal.udp.camera: must be the sensor's IPv4 address"),
            std::string::npos);
  EXPECT_NE(errorOf("[hal.udp]\nir = \"10.0.0.5:70000\"\n").find("hal.udp.ir: must be"),
            std::string::npos);
  EXPECT_EQ(errorOf("[hal.udp]\ncamera = \"10.0.0.5\"\nir = \"10.0.0.6:5000\"\n"), "accepted");
  EXPECT_NE(errorOf("[hal.udp]\nreceiver_priority = 80\n[daemon.realtime]\nfifo_priority = 80\n")
                .find("hal.udp.receiver_priority: 80 must be below daemon.realtime.fifo_priority "
                      "(80)"),
            std::string::npos);
  EXPECT_EQ(errorOf("[hal.udp]\nreceiver_priority = 0\n[daemon.realtime]\nfifo_priority = 80\n"),
            "accepted");
  EXPECT_NE(errorOf("[hal.udp]\nreceive_buffer_kib = 8\n").find("hal.udp.receive_buffer_kib"),
            std::string::npos);
  const auto sender = parseSender("10.0.0.5");
  ASSERT_TRUE(sender);
  EXPECT_EQ(sender->port, 0);  // any of its ports
  EXPECT_EQ(parseSender("10.0.0.5:5000")->port, 5000);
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

TEST(HalConfig, AMissingKeyFileIsAConfigErrorNamingTheKeyAndTheFile) {
  UdpConfig c;
  c.hmac_key_file = "/nonexistent/udp.key";
  try {
    udpAuthenticator(c);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("hal.udp.hmac_key_file: /nonexistent/udp.key: cannot "
                                         "read HMAC key file"),
              std::string::npos);
  }
  WalkersimConfig w;
  w.hmac_key_file = "/nonexistent/sim.key";
  try {
    walkersimSigner(c, w);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("walkersim.hmac_key_file: /nonexistent/sim.key"),
              std::string::npos);
  }
  c.authentication = "none";
  EXPECT_EQ(udpAuthenticator(c), nullptr);
  EXPECT_EQ(walkersimSigner(c, {}), nullptr);  // unsigned: nothing asks for a key
  EXPECT_EQ(simulatedUdpAuthenticator(c), nullptr);
  c.authentication = "hmac";
  EXPECT_NE(simulatedUdpAuthenticator(c), nullptr);
  EXPECT_EQ(simulatedUdpAuthenticator(c), simulatedUdpAuthenticator(c));  // one per process
}

}  // namespace
}  // namespace walker::app
