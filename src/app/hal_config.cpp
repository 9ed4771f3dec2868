#include "walker/app/hal_config.hpp"

#include <cmath>

#include "walker/app/config_table.hpp"
#include "walker/hal/process_info.hpp"

namespace walker::app {

namespace {

std::int64_t ns(double s) {
  return std::llround(s * 1e9);
}

void checkBaud(ConfigReader& r, const std::string& key, int baud) {
  if (!r.failed(key) && !hal::SerialPort::supportedBaud(baud))
    r.fail(key + ": " + std::to_string(baud) + " is not a baud rate termios supports");
}

void checkReopen(ConfigReader& r, const std::string& section, double min_s, double max_s) {
  if (max_s < min_s) r.fail(section + "reopen_max_s: must be >= " + section + "reopen_min_s");
}

}  // namespace

void readHalConfig(ConfigReader& r, HalConfig& h) {
  WalkerConfig all;
  all.hal = h;
  readConfigKeys(r, all, "hal.");
  h = all.hal;
  checkHalConfig(r, h);
}

void checkHalConfig(ConfigReader& r, const HalConfig& h) {
  checkBaud(r, "hal.imu.baud", h.imu.baud);
  checkReopen(r, "hal.imu.", h.imu.reopen_min_s, h.imu.reopen_max_s);

  const UdpConfig& u = h.udp;
  if (!hal::parseEndpoint(u.bind))
    r.fail("hal.udp.bind: must be an IPv4 address and port (\"127.0.0.1:47800\"), got \"" + u.bind +
           "\"");
  for (const auto& a : u.allow)
    if (!hal::parseIpv4(a)) r.fail("hal.udp.allow: \"" + a + "\" is not an IPv4 address");
  for (const auto& [key, text] : {std::pair{"hal.udp.camera", &u.camera}, {"hal.udp.ir", &u.ir}})
    if (!text->empty() && !parseSender(*text))
      r.fail(std::string(key) +
             ": must be the sensor's IPv4 address (\"192.168.1.20\") or "
             "address:port, got \"" +
             *text + "\"");
  if (u.authentication == "hmac" && u.hmac_key_file.empty())
    r.fail(
        "hal.udp.hmac_key_file: required when hal.udp.authentication = \"hmac\" (to accept "
        "unauthenticated datagrams, say so: hal.udp.authentication = \"none\")");

  const CanConfig& c = h.can;
  checkBaud(r, "hal.can.baud", c.baud);
  if (!r.failed("hal.can.bitrate") &&
      protocol::slcanBitrateCode(static_cast<std::uint32_t>(c.bitrate)) < 0)
    r.fail("hal.can.bitrate: " + std::to_string(c.bitrate) +
           " has no SLCAN code (10000, 20000, 50000, 100000, 125000, 250000, 500000, 800000, "
           "1000000)");
  checkReopen(r, "hal.can.", c.reopen_min_s, c.reopen_max_s);
}

void readWalkersimConfig(ConfigReader& r, WalkersimConfig& w) {
  WalkerConfig all;
  all.walkersim = w;
  readConfigKeys(r, all, "walkersim.");
  w = all.walkersim;
  checkWalkersimConfig(r, w);
}

void checkWalkersimConfig(ConfigReader& r, const WalkersimConfig& w) {
  if (!w.udp_target.empty() && !hal::parseEndpoint(w.udp_target))
    r.fail("walkersim.udp_target: must be an IPv4 address and port, got \"" + w.udp_target + "\"");
  r.crossCheck("walkersim.", w.devices.validate());  // adds: a stall shorter than its period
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

namespace {
/// The key of `key_file`, named by the configuration key that gave it; `why` ends the message.
std::unique_ptr<hal::HmacSha256> loadKey(const std::string& key, const std::string& key_file,
                                         const std::string& why = {}) {
  try {
    return std::make_unique<hal::HmacSha256>(hal::loadHmacKeyFile(key_file));
  } catch (const std::exception& e) {
    throw ConfigError(key + ": " + e.what() + why);
  }
}
}  // namespace

std::unique_ptr<hal::HmacSha256> udpAuthenticator(const UdpConfig& c) {
  if (c.authentication == "none") return nullptr;
  return loadKey("hal.udp.hmac_key_file", c.hmac_key_file,
                 " (hal.udp.authentication = \"hmac\" needs the key the senders sign with)");
}

std::unique_ptr<hal::HmacSha256> walkersimSigner(const UdpConfig& udp, const WalkersimConfig& w) {
  if (!w.hmac_key_file.empty()) return loadKey("walkersim.hmac_key_file", w.hmac_key_file);
  return udpAuthenticator(udp);
}

std::optional<gid_t> walkersimTtyGroup(const WalkersimConfig& w) {
  if (w.tty_group.empty()) return std::nullopt;
  std::string error;
  const auto gid = hal::lookupGroup(w.tty_group, error);
  if (!gid) throw ConfigError("walkersim.tty_group: " + error);
  return gid;
}

const hal::HmacSha256* simulatedUdpAuthenticator(const UdpConfig& c) {
  if (c.authentication == "none") return nullptr;
  static const hal::HmacSha256 key(hal::randomHmacKey());
  return &key;
}

hal::Endpoint udpEndpoint(const std::string& text, const std::string& key) {
  const auto e = hal::parseEndpoint(text);
  if (!e) throw ConfigError(key + ": \"" + text + "\" is not an IPv4 address and port");
  return *e;
}

std::optional<hal::Endpoint> parseSender(const std::string& text) {
  if (auto e = hal::parseEndpoint(text)) return e;
  if (auto a = hal::parseIpv4(text)) return hal::Endpoint{*a, 0};
  return std::nullopt;
}

hal::UdpReceiverOptions udpReceiverOptions(const UdpConfig& c,
                                           const protocol::MessageAuthenticator* auth) {
  hal::UdpReceiverOptions o;
  o.bind = udpEndpoint(c.bind, "hal.udp.bind");
  auto sender = [](const std::string& text, const char* key) -> std::optional<hal::Endpoint> {
    if (text.empty()) return std::nullopt;
    auto e = parseSender(text);
    if (!e) throw ConfigError(std::string(key) + ": \"" + text + "\" is not an IPv4 address");
    return e;
  };
  o.camera = sender(c.camera, "hal.udp.camera");
  o.ir = sender(c.ir, "hal.udp.ir");
  o.buffer_bytes = static_cast<std::size_t>(c.receive_buffer_kib) * 1024;
  o.fifo_priority = c.receiver_priority;
  o.cpus = c.receiver_cpus;
  o.filter = udpOptions(c, auth);
  return o;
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
