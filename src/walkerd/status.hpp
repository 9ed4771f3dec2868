#pragma once
// What `walkerctl status` shows, as the real-time loop last published it: a small, trivially
// copyable snapshot the loop stores into a util::SeqLock every few cycles (wait-free for the
// loop) and the control socket's thread reads and renders as JSON. Nothing here touches the
// loop's own state from another thread.
#include <array>
#include <cstdint>

#include <nlohmann/json.hpp>

#include "walker/app/control_loop.hpp"
#include "walker/control/supervisor.hpp"
#include "walker/hal/speed_datagram_filter.hpp"
#include "walker/protocol/speed_datagram.hpp"
#include "walker/util/histogram.hpp"

namespace walker::daemon {

struct TimingSummary {
  std::uint64_t count = 0;
  std::int64_t p50_ns = 0, p99_ns = 0, p999_ns = 0, max_ns = 0;
  std::int64_t sum_ns = 0;  // of every recorded value (the metrics' summary _sum)
};
TimingSummary summarize(const util::LatencyHistogram& h) noexcept;

/// The status' word for the datagrams' authentication: loud when there is none.
inline constexpr char kUdpAuthenticated[] = "hmac-sha256";
inline constexpr char kUdpUnauthenticated[] =
    "NONE - UNAUTHENTICATED: anyone who reaches hal.udp.bind can move the walker";

/// The last transitions, with when they happened: a fixed ring the loop pushes on every
/// transition (LoopRunner::after), the newest at (total - 1) % kCapacity.
struct RecentTransitions {
  static constexpr std::size_t kCapacity = 8;
  struct Entry {
    double t_s = 0.0;                          // the cycle's time on the loop clock
    std::uint8_t from = 0, to = 0, cause = 0;  // control::Mode, control::Mode, control::Cause
  };
  std::array<Entry, kCapacity> entries{};
  std::uint64_t total = 0;  // transitions ever pushed
  void push(const Entry& e) noexcept {
    entries[total % kCapacity] = e;
    ++total;
  }
};

struct StatusSnapshot {
  double t_s = 0.0;
  std::uint64_t cycles = 0;
  std::uint8_t mode = 0, phase = 0, armed = 0, latched = 0, last_cause = 0, health = 0;
  float fall_probability = 0.0F;
  std::uint8_t fall_alarm = 0;
  std::uint8_t fall_model = 0;
  double imu_age_s = 0.0, speed_age_s = 0.0, pose_age_s = 0.0, drive_age_s = 0.0;
  std::uint64_t overruns = 0, skipped_deadlines = 0;
  std::uint64_t imu_samples = 0, imu_checksum_errors = 0, imu_lost = 0, imu_disconnects = 0;
  std::uint64_t imu_resyncs = 0, imu_time_backwards = 0;
  // Issue 22: camera poses refused as jumps, the drives' feedback against the camera (m/s),
  // cycles whose solve failed, and the faults injected (walkerctl inject).
  std::uint64_t pose_implausible = 0;
  double drive_disagreement_mps = 0.0;
  std::uint64_t solver_failures = 0;
  std::uint64_t injected_qp_failures = 0, injected_overruns = 0;
  std::uint8_t udp_authenticated = 1;  // 0: hal.udp.authentication = "none"
  // The datagrams by sender role (hal::UdpRole: camera, ir, unknown), every reason counted;
  // the totals of `walkerctl status` are their sums.
  std::array<hal::UdpRoleStats, hal::kUdpRoleCount> udp_roles{};
  std::uint64_t udp_sensor_checksum_errors = 0, udp_channel_errors = 0;
  hal::UdpRoleStats udpTotal() const noexcept {
    hal::UdpRoleStats t;
    for (const auto& r : udp_roles)
      t += r;
    return t;
  }
  std::uint64_t can_rx = 0, can_tx = 0, can_error_frames = 0, drive_fault_frames = 0;
  std::uint64_t can_silent_events = 0;
  std::uint8_t bus_state = 0;
  std::uint64_t records_dropped = 0, events_dropped = 0;
  std::uint64_t fall_alarms = 0;
  // The graded response (issue 21): the risk tier (0 none, 1 caution, 2 fall_guard), the
  // control::FallSource bits that hold it now, and how often each tier was entered (FALL_GUARD by
  // source: lstm, displacement, speed_gap, lean — the order of kRiskSourceNames).
  std::uint8_t risk_tier = 0;
  std::uint8_t risk_sources = 0;
  std::uint64_t caution_entries = 0;
  std::array<std::uint64_t, 4> fall_guard_entries_by_source{};
  std::array<std::uint64_t, control::kCauseCount> transitions{};
  TimingSummary lateness, compute;
  TimingSummary lateness_window;          // the last completed window of LoopRunner::kWindowCycles
  std::uint64_t lateness_window_end = 0;  // the cycle that ended it; 0: none completed yet
  TimingSummary compute_window;           // the same window's compute times
  // What the operator's screen shows beside the above (walkerctl monitor): the forces commanded
  // this cycle against their limit, the walker's (camera) and the patient's (IR) velocity, and
  // the counters the inputs' rates come from (cycles that brought a newer speed, pose; drive
  // feedback frames). A rate is a difference of two snapshots over their t_s.
  std::array<double, 4> force_command_n{};
  double force_limit_n = 0.0;
  std::uint8_t drives_enabled = 0;
  std::array<double, 3> walker_velocity{};   // vx, vy (m/s), vθ (rad/s)
  std::array<double, 3> patient_velocity{};  // the same
  std::uint64_t speed_updates = 0, pose_updates = 0, drive_feedback = 0;
  RecentTransitions recent;  // pushed by the loop on every transition, not by snapshot()
};

/// The tiers' and the sources' names in the status and the metrics, by value and by bit.
inline constexpr const char* kRiskTierNames[] = {"none", "caution", "fall_guard"};
inline constexpr const char* kRiskSourceNames[] = {"lstm", "displacement", "speed_gap", "lean"};

/// Fills `s` from the loop (allocation-free; the loop's thread only).
void snapshot(StatusSnapshot& s, const cycle::CycleOutput& out, const app::ControlLoop& loop,
              const util::LatencyHistogram& lateness, const util::LatencyHistogram& compute,
              std::uint64_t records_dropped, std::uint64_t events_dropped) noexcept;

/// The snapshot as the `status` reply's body.
nlohmann::ordered_json statusJson(const StatusSnapshot& s);

}  // namespace walker::daemon
