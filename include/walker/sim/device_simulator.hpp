#pragma once
// The simulated walker as its devices speak (SPEC §9): the plant, patient and sensors of
// SimulatedWalker behind the real wire protocols — the chest IMU as a WitMotion byte stream,
// the drives behind an SLCAN adapter (force commands and heartbeats in; feedback, status and
// fault frames out), the IR sensor and the camera as speed/pose datagrams — with seeded fault
// injection on every link. Pure: it only fills and drains byte queues. walkersim moves those
// bytes through pseudo-terminals and UDP in real time; the in-process simulated HAL
// (hal/sim_hal.hpp) moves them in memory on a virtual clock. Either way the daemon's decoders
// see exactly what a real device would send.
//
// The simulated drives behave like CAN drives with a watchdog: they apply the last
// WheelCommand only while the heartbeat says `enable` and both arrived within
// drive_timeout_s; otherwise they command zero force, and a timeout is reported as a fault
// (DriveStatus bit CommandTimeout, one DriveFault frame per wheel at its onset).
#include <array>
#include <cstdint>
#include <span>
#include <string>

#include "walker/protocol/authenticator.hpp"
#include "walker/protocol/slcan.hpp"
#include "walker/protocol/speed_datagram.hpp"
#include "walker/protocol/wheel_frames.hpp"
#include "walker/sim/simulated_walker.hpp"
#include "walker/util/ring_buffer.hpp"
#include "walker/util/rng.hpp"

namespace walker::sim {

struct WireFaults {
  double imu_garbage_probability = 0.0;  // per IMU cycle: 1–16 random bytes before it
  double imu_drop_probability = 0.0;     // per IMU cycle: the cycle is never sent
  double imu_stall_period_s = 0.0;       // every this long (0 = never) the IMU link stalls ...
  double imu_stall_s = 0.0;              // ... for this long, then delivers the backlog at once
  double udp_loss_probability = 0.0;
  double udp_duplicate_probability = 0.0;
  double udp_reorder_probability = 0.0;  // the datagram is held back and sent after the next
  double can_error_probability = 0.0;    // a frame from the host is refused with BEL, dropped
  // Run-time faults of walkersim's fault schedule (`--fault`, docs/walkersim.md): no config
  // keys, they are switched on and off at a known instant.
  double imu_checksum_probability = 0.0;  // per IMU cycle: one packet's checksum byte is wrong
  std::int64_t imu_time_jump_ms = 0;      // added to the device time of the 0x50 packets
  std::uint8_t udp_mute = 0;              // datagram types not sent: bit 0 speed, bit 1 pose
  std::uint8_t udp_nonfinite = 0;         // datagram types sent with NaN velocities (same bits)
  std::int64_t udp_sequence_jump = 0;     // added to the sequence numbers (a sender's clock jump)
  double udp_pose_offset_m = 0.0;         // added to the camera pose's x (a tracker's jump)
  double udp_pose_turn_rad = 0.0;         // added to the camera pose's heading
  bool can_silent = false;                // the drives stop answering: no frame reaches the host
  bool can_bus_off = false;           // the adapter left the bus: frames refused with BEL, none in
  std::uint8_t can_status_flags = 0;  // reported in every F reply (error-passive, overrun …)
  bool can_freeze = false;  // DriveFeedback repeats the rim speeds of the onset, the plant moves on
  std::string validate() const;
};

struct DeviceSimParams {
  bool imu_time_packets = true;    // lead every IMU cycle with a 0x50 time packet
  double imu_clock_start_s = 0.0;  // the IMU's clock at t = 0, seconds since its midnight
  double drive_feedback_rate_hz = 100.0;
  double drive_status_rate_hz = 10.0;
  double drive_timeout_s = 0.1;
  std::uint64_t fault_seed = 1;
  // The bus's bitrate. An adapter set (S) to another one delivers nothing either way, as a
  // real bus at the wrong bitrate: every frame is an error, no frame is received.
  int can_bitrate = 500000;
  // A strict Lawicel adapter: C on a closed channel is answered with BEL (lenient: CR).
  bool slcan_strict_close = false;
  WireFaults faults;
  std::string validate() const;
};

struct DeviceSimStats {
  std::uint64_t imu_samples = 0;  // cycles put on the wire
  std::uint64_t imu_dropped = 0;
  std::uint64_t imu_garbage_bursts = 0;
  std::uint64_t imu_garbage_bytes = 0;
  std::uint64_t imu_stalls = 0;
  std::uint64_t imu_overflow_bytes = 0;  // lost because nobody read the IMU stream
  std::uint64_t udp_datagrams = 0;       // queued for sending (duplicates included)
  std::uint64_t udp_lost = 0;
  std::uint64_t udp_duplicated = 0;
  std::uint64_t udp_reordered = 0;
  std::uint64_t udp_overflow = 0;        // lost because nobody took them
  std::uint64_t can_rx_frames = 0;       // frames accepted from the host
  std::uint64_t can_tx_frames = 0;       // frames sent to the host
  std::uint64_t can_error_replies = 0;   // injected BEL replies
  std::uint64_t can_refused = 0;         // frames or commands refused by the adapter's rules
  std::uint64_t can_malformed = 0;       // host lines that were not SLCAN
  std::uint64_t can_overflow_bytes = 0;  // lost because nobody read the adapter
  std::uint64_t commands = 0;            // WheelCommand frames received
  std::uint64_t heartbeats = 0;
  std::uint64_t drive_timeouts = 0;
  std::uint64_t imu_bad_checksums = 0;    // IMU cycles sent with a wrong checksum
  std::uint64_t can_silenced_frames = 0;  // drive frames not delivered (silent, bus-off, bitrate)
};

class DeviceSimulator {
 public:
  // Output queues sized so that walkersim is never the weak link: 15 s of IMU stream and 20 s
  // of drive traffic survive a client that stops reading (a stalled process on a busy
  // machine). A real UART path buffers far less (the tty layer keeps at most 64 KiB).
  static constexpr std::size_t kImuQueue = std::size_t{1} << 18;
  static constexpr std::size_t kCanQueue = std::size_t{1} << 16;
  static constexpr std::size_t kDatagramQueue = 64;

  /// Throws std::invalid_argument (naming the field) for invalid parameters. `auth`, when
  /// given, signs every datagram and must outlive the simulator; `patient_path` is the path a
  /// leading patient walks (SimulatedWalker), and must outlive it too.
  DeviceSimulator(const SimParams& sim, const DeviceSimParams& devices,
                  const protocol::MessageAuthenticator* auth = nullptr,
                  const path::Path* patient_path = nullptr);

  /// Runs the walker tick by tick up to `t_ns`, putting every sensor sample on its wire.
  /// False once the simulation failed (walker().error()).
  bool advanceTo(std::int64_t t_ns) noexcept;
  std::int64_t nowNs() const noexcept { return walker_.nowNs(); }

  /// IMU → host: pending WitMotion bytes (none while the link is stalled).
  std::size_t readImu(std::span<std::uint8_t> out) noexcept;
  /// Adapter → host: pending SLCAN bytes (replies and drive frames).
  std::size_t readCan(std::span<std::uint8_t> out) noexcept;
  /// Host → adapter: SLCAN commands and frames, acted on at once.
  void writeCan(std::span<const std::uint8_t> bytes) noexcept;
  /// The next datagram for the host (its size), 0 when none is pending.
  std::size_t takeDatagram(std::span<std::uint8_t> out) noexcept;

  /// Changes the injected wire faults from now on (a test's or the soak's fault schedule).
  /// Refuses (false) faults that do not validate.
  bool setFaults(const WireFaults& faults) noexcept;
  /// The IMU link goes silent for `ns` from now, then delivers its backlog at once.
  void stallImu(std::int64_t ns) noexcept { stall_until_ns_ = walker_.nowNs() + ns; }
  /// Discards the IMU bytes not yet read (a device unplugged: what it had queued is gone).
  void discardImu() noexcept;
  const WireFaults& faults() const noexcept { return params_.faults; }

  SimulatedWalker& walker() noexcept { return walker_; }
  const SimulatedWalker& walker() const noexcept { return walker_; }
  const DeviceSimStats& stats() const noexcept { return stats_; }
  bool canChannelOpen() const noexcept { return can_open_; }
  protocol::DriveState driveState() const noexcept { return drive_state_; }
  /// The last WheelCommand's forces (stats().commands counts them) and the last Heartbeat's
  /// Enable bit, as the drives received them: walkersim's record of what walkerd commanded.
  const Vec4& commandedForces() const noexcept { return command_; }
  bool heartbeatEnable() const noexcept { return enable_; }

 private:
  struct Datagram {
    std::array<std::uint8_t, protocol::kDatagramMaxSize> bytes{};
    std::size_t size = 0;
  };

  void pumpSensors() noexcept;
  void emitImu(const msg::ImuSample& s) noexcept;
  void emitDatagram(const protocol::SpeedDatagram& d) noexcept;
  void queueDatagram(const Datagram& d) noexcept;
  void emitCanLine(std::span<const char> line) noexcept;
  void emitCanFrame(const protocol::CanFrame& f) noexcept;
  void reply(protocol::SlcanKind kind, std::uint8_t value = 0) noexcept;
  void onHostMessage(const protocol::SlcanMessage& m) noexcept;
  void onHostFrame(const protocol::CanFrame& f) noexcept;
  void stepDrives() noexcept;
  bool chance(double p) noexcept { return p > 0.0 && fault_rng_.uniform() < p; }

  DeviceSimParams params_;
  const protocol::MessageAuthenticator* auth_;
  SimulatedWalker walker_;
  util::Rng fault_rng_;
  std::int64_t feedback_every_;
  std::int64_t status_every_;
  std::int64_t tick_ = 0;

  util::RingBuffer<std::uint8_t, kImuQueue> imu_out_;
  std::int64_t stall_until_ns_ = -1;
  std::int64_t next_stall_ns_ = -1;

  util::RingBuffer<Datagram, kDatagramQueue> datagrams_;
  Datagram held_;  // a datagram being reordered
  bool holding_ = false;
  bool frozen_ = false;             // WireFaults::can_freeze took effect
  Vec4 frozen_rim_ = Vec4::Zero();  // ... with these rim speeds
  std::uint32_t speed_sequence_ = 0;
  std::uint32_t pose_sequence_ = 0;

  protocol::SlcanParser host_parser_;
  util::RingBuffer<std::uint8_t, kCanQueue> can_out_;
  bool can_open_ = false;
  bool bitrate_matches_ = true;  // the adapter's S bitrate is the bus's
  bool error_since_status_ = false;
  Vec4 command_ = Vec4::Zero();
  std::int64_t command_ns_ = -1;
  std::int64_t heartbeat_ns_ = -1;
  bool enable_ = false;
  protocol::DriveState drive_state_ = protocol::DriveState::kDisabled;
  std::uint8_t drive_faults_ = 0;
  std::uint8_t status_counter_ = 0;

  DeviceSimStats stats_;
};

}  // namespace walker::sim
