// The configuration table, part 4: the devices walkerd talks to, and walkersim's simulated walker
// behind the same protocols.
#include "config_table_builder.hpp"

namespace walker::app::table {

namespace {

void halKeys(Builder& b) {
  using I = ImuConfig;
  b.section("hal.imu", "Devices (SPEC §9; wire formats in docs/protocols.md).",
            "chest IMU, WitMotion standard protocol over a serial port");
  auto i = b.keysOf([](auto& c) -> auto& { return c.hal.imu; });
  i.key("device", &I::device).path().nonEmpty();
  i.key("baud", &I::baud).closed(1200, 4000000).doc("a rate termios supports");
  i.key("rate_hz", &I::rate_hz)
      .closed(1.0, 1000.0)
      .unit("Hz")
      .doc("the IMU's configured output rate (only used to count gaps)");
  i.key("require_angle", &I::require_angle)
      .doc("a sample needs the 0x53 angle packet (0x51 and 0x52 always)");
  i.key("reopen_min_s", &I::reopen_min_s)
      .closed(0.001, 60.0)
      .unit("s")
      .doc("after a failure: first reopen attempt, doubling up to max");
  i.key("reopen_max_s", &I::reopen_max_s).closed(0.001, 600.0).unit("s").doc(">= reopen_min_s");

  using U = UdpConfig;
  b.section("hal.udp", {}, "patient speed (IR) and robot pose (camera) datagrams");
  auto u = b.keysOf([](auto& c) -> auto& { return c.hal.udp; });
  u.key("bind", &U::bind).nonEmpty().doc("IPv4 address:port");
  u.key("allow", &U::allow).doc("sender IPv4 addresses, e.g. [\"192.168.1.20\"]; empty = any");
  u.key("authentication", &U::authentication)
      .oneOf({"hmac", "none"})
      .doc(
          "hmac: each datagram must carry a valid HMAC-SHA256 tag; none: anyone on the network "
          "can move the walker (logged at start and in walkerctl status as UNAUTHENTICATED)");
  u.key("hmac_key_file", &U::hmac_key_file)
      .path()
      .doc(
          "the key as hex text, >= 32 digits (walkerctl udp-key FILE makes one); a regular file "
          "without any permission for group or others (chmod 600)");
  u.key("restart_after_s", &U::restart_after_s)
      .closed(0.01, 3600.0)
      .unit("s")
      .doc("a sender silent this long may restart its sequence numbers");
  u.key("camera", &U::camera)
      .doc(
          "the camera's IPv4 address (or address:port): its datagrams get their own socket, "
          "connected to it; \"\" = one socket for every sender");
  u.key("ir", &U::ir).doc("the IR speed sensor's address, as camera");
  u.key("receive_buffer_kib", &U::receive_buffer_kib)
      .closed(64, 65536)
      .unit("KiB")
      .doc(
          "each socket's receive buffer: what arrives while the receiver thread waits for a CPU "
          "(net.core.rmem_max caps it without CAP_NET_ADMIN: one warning with the size obtained)");
  u.key("receiver_priority", &U::receiver_priority)
      .closed(0, 98)
      .doc(
          "SCHED_FIFO priority of the receiver thread, below daemon.realtime.fifo_priority "
          "(0 = normal scheduling)");
  u.key("receiver_cpus", &U::receiver_cpus)
      .closed(0, 1023)
      .doc("CPUs for the receiver thread, best not the loop's; empty = any");

  using C = CanConfig;
  b.section("hal.can", {}, "wheel drives, frames in config/walker.dbc");
  auto c = b.keysOf([](auto& w) -> auto& { return w.hal.can; });
  c.key("transport", &C::transport).oneOf({"socketcan", "slcan"});
  c.key("interface", &C::interface).nonEmpty().doc("socketcan interface");
  c.key("device", &C::device).path().nonEmpty().doc("slcan: the USB-CAN adapter's serial port");
  c.key("baud", &C::baud)
      .closed(1200, 4000000)
      .doc("slcan: serial baud (USB CDC adapters and ptys ignore it)");
  c.key("bitrate", &C::bitrate)
      .closed(10000, 1000000)
      .unit("bit/s")
      .doc("slcan: CAN bitrate it sets (socketcan: set with `ip link`)");
  c.key("slcan_replies", &C::slcan_replies)
      .doc("slcan: the adapter answers commands with CR / BEL");
  c.key("reopen_min_s", &C::reopen_min_s).closed(0.001, 60.0).unit("s");
  c.key("reopen_max_s", &C::reopen_max_s).closed(0.001, 600.0).unit("s").doc(">= reopen_min_s");
}

void walkersimKeys(Builder& b) {
  using W = WalkersimConfig;
  b.section("walkersim",
            "walkersim: the simulated walker ([sim]) behind the real protocols "
            "(docs/walkersim.md).");
  auto w = b.keysOf([](auto& c) -> auto& { return c.walkersim; });
  w.key("imu_link", &W::imu_link)
      .path()
      .doc("also make this symbolic link to the IMU pty, e.g. \"/tmp/walker-imu\"");
  w.key("can_link", &W::can_link).path().doc("... and this one to the SLCAN pty");
  w.key("udp_target", &W::udp_target).doc("where to send the datagrams; empty = hal.udp.bind");
  w.key("hmac_key_file", &W::hmac_key_file)
      .path()
      .doc("sign the datagrams with this key; empty = hal.udp's (unsigned with \"none\")");
  w.key("tty_group", &W::tty_group)
      .doc(
          "its pseudo-terminals' group, mode 0660, as a USB serial adapter's (root:dialout): "
          "walkerd.service's SupplementaryGroups=dialout opens them; walkersim must be root or "
          "in the group; empty = as devpts makes them (walkersim's user, group tty, 0620)");
  using D = sim::DeviceSimParams;
  auto d = b.keysOf([](auto& c) -> auto& { return c.walkersim.devices; });
  d.key("imu_clock_start_s", &D::imu_clock_start_s)
      .closed(0.0, 86399.999)
      .unit("s")
      .doc("the IMU's clock at the start, since its midnight (86395: it crosses midnight)");
  d.key("imu_time_packets", &D::imu_time_packets)
      .doc("lead each IMU cycle with a 0x50 time packet (gap detection)");
  d.key("drive_feedback_rate_hz", &D::drive_feedback_rate_hz).positive().unit("Hz");
  d.key("drive_status_rate_hz", &D::drive_status_rate_hz).positive().unit("Hz");
  d.key("drive_timeout_s", &D::drive_timeout_s)
      .positive()
      .unit("s")
      .doc("the drives stop without heartbeat + command for this long");
  d.key("fault_seed", &D::fault_seed);
  d.key("can_bitrate", &D::can_bitrate)
      .closed(10000, 1000000)
      .unit("bit/s")
      .doc("the simulated bus's; an adapter set to another one sees no frame either way");
  d.key("slcan_strict_close", &D::slcan_strict_close)
      .doc("answer C on a closed channel with BEL, as strict Lawicel adapters do");

  using F = sim::WireFaults;
  b.section("walkersim.faults", {}, "injected on the wires; all off by default");
  auto f = b.keysOf([](auto& c) -> auto& { return c.walkersim.devices.faults; });
  f.key("imu_garbage_probability", &F::imu_garbage_probability)
      .closed(0.0, 1.0)
      .doc("per IMU cycle: 1-16 random bytes before it");
  f.key("imu_drop_probability", &F::imu_drop_probability)
      .closed(0.0, 1.0)
      .doc("per IMU cycle: not sent");
  f.key("imu_stall_period_s", &F::imu_stall_period_s)
      .nonNegative()
      .unit("s")
      .doc("every this long (0 = never) the IMU link stalls ...");
  f.key("imu_stall_s", &F::imu_stall_s)
      .nonNegative()
      .unit("s")
      .doc("... for this long (< the period), then delivers its backlog at once");
  f.key("udp_loss_probability", &F::udp_loss_probability).closed(0.0, 1.0);
  f.key("udp_duplicate_probability", &F::udp_duplicate_probability).closed(0.0, 1.0);
  f.key("udp_reorder_probability", &F::udp_reorder_probability)
      .closed(0.0, 1.0)
      .doc("held back and sent after the next datagram");
  f.key("can_error_probability", &F::can_error_probability)
      .closed(0.0, 1.0)
      .doc("a frame from walkerd is refused with BEL and dropped");
}

}  // namespace

void addHalKeys(Builder& b) {
  halKeys(b);
  walkersimKeys(b);
}

}  // namespace walker::app::table
