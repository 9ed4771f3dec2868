#include "walker/app/hal_config.hpp"

#include <cmath>

namespace walker::app {

namespace {

std::int64_t ns(double s) {
  return std::llround(s * 1e9);
}

void checkBaud(ConfigReader& r, const std::string& key, int baud) {
  if (!hal::SerialPort::supportedBaud(baud))
    r.fail(key + ": " + std::to_string(baud) + " is not a baud rate termios supports");
}

}  // namespace

void readHalConfig(ConfigReader& r, HalConfig& h) {
  ImuConfig& i = h.imu;
  r.string("hal.imu.device", i.device);
  r.integer("hal.imu.baud", i.baud, 1200, 4000000);
  checkBaud(r, "hal.imu.baud", i.baud);
  r.number("hal.imu.rate_hz", i.rate_hz, Range::closed(1.0, 1000.0));
  r.boolean("hal.imu.require_angle", i.require_angle);
  r.number("hal.imu.reopen_min_s", i.reopen_min_s, Range::closed(0.001, 60.0));
  r.number("hal.imu.reopen_max_s", i.reopen_max_s, Range::closed(0.001, 600.0));
  if (i.reopen_max_s < i.reopen_min_s)
    r.fail("hal.imu.reopen_max_s: must be >= hal.imu.reopen_min_s");

  UdpConfig& u = h.udp;
  r.string("hal.udp.bind", u.bind);
  if (!hal::parseEndpoint(u.bind))
    r.fail("hal.udp.bind: must be an IPv4 address and port (\"127.0.0.1:47800\"), got \"" + u.bind +
           "\"");
  r.stringList("hal.udp.allow", u.allow);
  for (const auto& a : u.allow)
    if (!hal::parseIpv4(a)) r.fail("hal.udp.allow: \"" + a + "\" is not an IPv4 address");
  r.string("hal.udp.hmac_key_file", u.hmac_key_file);
  r.number("hal.udp.restart_after_s", u.restart_after_s, Range::closed(0.01, 3600.0));

  CanConfig& c = h.can;
  r.string("hal.can.transport", c.transport, {"socketcan", "slcan"});
  r.string("hal.can.interface", c.interface);
  r.string("hal.can.device", c.device);
  r.integer("hal.can.baud", c.baud, 1200, 4000000);
  checkBaud(r, "hal.can.baud", c.baud);
  r.integer("hal.can.bitrate", c.bitrate, 10000, 1000000);
  if (protocol::slcanBitrateCode(static_cast<std::uint32_t>(c.bitrate)) < 0)
    r.fail("hal.can.bitrate: " + std::to_string(c.bitrate) +
           " has no SLCAN code (10000, 20000, 50000, 100000, 125000, 250000, 500000, 800000, "
           "1000000)");
  r.boolean("hal.can.slcan_replies", c.slcan_replies);
  r.number("hal.can.reopen_min_s", c.reopen_min_s, Range::closed(0.001, 60.0));
  r.number("hal.can.reopen_max_s", c.reopen_max_s, Range::closed(0.001, 600.0));
  if (c.reopen_max_s < c.reopen_min_s)
    r.fail("hal.can.reopen_max_s: must be >= hal.can.reopen_min_s");
}

void readWalkersimConfig(ConfigReader& r, WalkersimConfig& w) {
  r.string("walkersim.imu_link", w.imu_link);
  r.string("walkersim.can_link", w.can_link);
  r.string("walkersim.udp_target", w.udp_target);
  if (!w.udp_target.empty() && !hal::parseEndpoint(w.udp_target))
    r.fail("walkersim.udp_target: must be an IPv4 address and port, got \"" + w.udp_target + "\"");
  r.string("walkersim.hmac_key_file", w.hmac_key_file);
  sim::DeviceSimParams& d = w.devices;
  r.boolean("walkersim.imu_time_packets", d.imu_time_packets);
  r.number("walkersim.drive_feedback_rate_hz", d.drive_feedback_rate_hz, Range::positive());
  r.number("walkersim.drive_status_rate_hz", d.drive_status_rate_hz, Range::positive());
  r.number("walkersim.drive_timeout_s", d.drive_timeout_s, Range::positive());
  r.unsignedInteger("walkersim.fault_seed", d.fault_seed);
  sim::WireFaults& f = d.faults;
  const std::string s = "walkersim.faults.";
  const Range p = Range::closed(0.0, 1.0);
  r.number(s + "imu_garbage_probability", f.imu_garbage_probability, p);
  r.number(s + "imu_drop_probability", f.imu_drop_probability, p);
  r.number(s + "imu_stall_period_s", f.imu_stall_period_s, Range::nonNegative());
  r.number(s + "imu_stall_s", f.imu_stall_s, Range::nonNegative());
  r.number(s + "udp_loss_probability", f.udp_loss_probability, p);
  r.number(s + "udp_duplicate_probability", f.udp_duplicate_probability, p);
  r.number(s + "udp_reorder_probability", f.udp_reorder_probability, p);
  r.number(s + "can_error_probability", f.can_error_probability, p);
  if (auto e = d.validate(); !e.empty()) r.fail("walkersim." + e);
}

protocol::WitMotionConfig witMotionConfig(const ImuConfig& c) {
  return {c.rate_hz, c.require_angle};
}

hal::SerialSettings imuSerialSettings(const ImuConfig& c) {
  return {c.device, c.baud, {ns(c.reopen_min_s), ns(c.reopen_max_s)}};
}

hal::SerialSettings canSerialSettings(const CanConfig& c) {
  return {c.device, c.baud, {ns(c.reopen_min_s), ns(c.reopen_max_s)}};
}

std::unique_ptr<hal::HmacSha256> loadAuthenticator(const std::string& key_file) {
  if (key_file.empty()) return nullptr;
  try {
    return std::make_unique<hal::HmacSha256>(hal::loadHmacKeyFile(key_file));
  } catch (const std::exception& e) {
    throw ConfigError(e.what());
  }
}

hal::Endpoint udpEndpoint(const std::string& text, const std::string& key) {
  const auto e = hal::parseEndpoint(text);
  if (!e) throw ConfigError(key + ": \"" + text + "\" is not an IPv4 address and port");
  return *e;
}

hal::UdpSpeedOptions udpOptions(const UdpConfig& c, const protocol::MessageAuthenticator* auth) {
  hal::UdpSpeedOptions o;
  for (const auto& a : c.allow) {
    const auto ip = hal::parseIpv4(a);
    if (!ip) throw ConfigError("hal.udp.allow: \"" + a + "\" is not an IPv4 address");
    o.allow.push_back(*ip);
  }
  o.auth = auth;
  o.restart_after_ns = ns(c.restart_after_s);
  return o;
}

}  // namespace walker::app
