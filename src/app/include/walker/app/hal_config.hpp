#pragma once
// [hal] (the devices walkerd talks to) and [walkersim] (the simulated walker behind the same
// protocols) of config/walkerd.toml, and the factories that open the real devices from them.
#include <sys/types.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "walker/app/config_reader.hpp"
#include "walker/hal/clock.hpp"
#include "walker/hal/hmac_sha256.hpp"
#include "walker/hal/serial_port.hpp"
#include "walker/hal/udp_receiver.hpp"
#include "walker/hal/udp_socket.hpp"
#include "walker/hal/udp_speed_source.hpp"
#include "walker/hal/wheel_bus.hpp"
#include "walker/protocol/witmotion.hpp"
#include "walker/sim/device_simulator.hpp"

namespace walker::app {

struct ImuConfig {
  std::string device = "/dev/ttyUSB0";
  int baud = 921600;
  double rate_hz = 400.0;  // the IMU's configured output rate (gap detection)
  bool require_angle = true;
  double reopen_min_s = 0.1;
  double reopen_max_s = 5.0;
};

struct UdpConfig {
  std::string bind = "127.0.0.1:47800";
  std::vector<std::string> allow;  // sender IPv4 addresses; empty = any
  // "hmac": every datagram must carry a valid HMAC-SHA256 under hmac_key_file's key; "none": no
  // authentication at all, only by this explicit setting (logged and shown loudly).
  std::string authentication = "hmac";
  std::string hmac_key_file = "udp.key";
  double restart_after_s = 2.0;  // a sender silent this long may restart its sequence
  // The sensors' addresses ("a.b.c.d" or "a.b.c.d:port"); empty = not named (one socket for
  // every sender). Named, each gets a socket connected to it (hal/udp_receiver.hpp).
  std::string camera;
  std::string ir;
  int receive_buffer_kib = 1024;   // each socket's receive buffer
  int receiver_priority = 70;      // SCHED_FIFO of the receiver thread; below the loop's; 0 = none
  std::vector<int> receiver_cpus;  // its CPUs (keep it off the loop's); empty = any
};

struct CanConfig {
  std::string transport = "socketcan";  // socketcan | slcan
  std::string interface = "can0";       // socketcan
  std::string device = "/dev/ttyACM0";  // slcan adapter
  int baud = 115200;                    // slcan serial line (USB CDC adapters and ptys ignore it)
  int bitrate = 500000;                 // slcan sets it (Sn); for socketcan `ip link` does
  bool slcan_replies = true;            // the adapter answers commands with CR / BEL
  double reopen_min_s = 0.1;
  double reopen_max_s = 5.0;
};

struct HalConfig {
  ImuConfig imu;
  UdpConfig udp;
  CanConfig can;
};

struct WalkersimConfig {
  std::string imu_link;       // symbolic link to the IMU pty; empty = none
  std::string can_link;       // symbolic link to the SLCAN pty; empty = none
  std::string udp_target;     // where datagrams go; empty = hal.udp.bind
  std::string hmac_key_file;  // sign datagrams; empty = hal.udp's key (unsigned with "none")
  std::string tty_group = "dialout";  // its ptys' group, mode 0660; empty = devpts' ownership
  sim::DeviceSimParams devices;
};

/// Read [hal] / [walkersim] through the configuration table, then check them (below).
void readHalConfig(ConfigReader& r, HalConfig& hal);
void readWalkersimConfig(ConfigReader& r, WalkersimConfig& w);
/// What a range cannot say of [hal]: baud rates termios supports, a bitrate with an SLCAN code,
/// parseable addresses, reopen_max_s >= reopen_min_s.
void checkHalConfig(ConfigReader& r, const HalConfig& hal);
/// [walkersim]: a parseable udp_target, an IMU stall shorter than its period.
void checkWalkersimConfig(ConfigReader& r, const WalkersimConfig& w);

protocol::WitMotionConfig witMotionConfig(const ImuConfig& c);
hal::SerialSettings imuSerialSettings(const ImuConfig& c);
hal::SerialSettings canSerialSettings(const CanConfig& c);

/// The receiver's authenticator on real devices: hal.udp.hmac_key_file's key, nullptr when
/// hal.udp.authentication = "none". Throws ConfigError naming the configuration key, the file and
/// the problem when the key cannot be used (so does walkersimSigner).
std::unique_ptr<hal::HmacSha256> udpAuthenticator(const UdpConfig& c);
/// What walkersim signs with: walkersim.hmac_key_file, else hal.udp's key; nullptr (unsigned)
/// when neither applies.
std::unique_ptr<hal::HmacSha256> walkersimSigner(const UdpConfig& udp, const WalkersimConfig& w);
/// walkersim.tty_group's gid, nullopt when it is empty; throws ConfigError naming the key when
/// the system has no such group.
std::optional<gid_t> walkersimTtyGroup(const WalkersimConfig& w);
/// The in-process simulated walker's datagram key when hal.udp.authentication = "hmac" (nullptr
/// for "none"): one random key per process, shared by the simulated sensors and the receiver, so
/// that the authenticated path runs as on the walker without a key file to provide.
const hal::HmacSha256* simulatedUdpAuthenticator(const UdpConfig& c);

/// hal.udp as receiver options (addresses parsed); throws ConfigError for a bad address.
hal::UdpSpeedOptions udpOptions(const UdpConfig& c, const protocol::MessageAuthenticator* auth);
hal::Endpoint udpEndpoint(const std::string& text, const std::string& key);
/// A sensor's address, "a.b.c.d" (any port: port 0) or "a.b.c.d:port"; nullopt when neither.
std::optional<hal::Endpoint> parseSender(const std::string& text);
/// hal.udp as the receiver thread's options (addresses parsed; throws ConfigError for a bad one).
hal::UdpReceiverOptions udpReceiverOptions(const UdpConfig& c,
                                           const protocol::MessageAuthenticator* auth);

}  // namespace walker::app
