#pragma once
// The thin loop around the control cycle (SPEC §2): it owns the clock, the devices and the
// timing; the cycle (cycle/control_cycle.hpp) owns every decision. One runCycle():
//
//   sleep until the deadline (absolute: the period never drifts by the time a cycle took) →
//   1. drain the IMU   2. the newest speed/pose (the receiver thread's, or drained in-process)
//   3. drain the drives' frames →
//   the cycle's step (4.–6., 8.) → 7. write the force command + heartbeat, service the bus
//
// Overrun policy: a cycle that starts more than one period late, or computes for longer than
// a period, is an overrun; missed deadlines are skipped (never made up in a burst), counted, and
// the supervisor stops the walker after loop.overrun_streak of them. On the simulated HAL's
// virtual clock nothing is ever late and compute time does not count as overrun, so a
// simulated run is the same whatever the machine is doing. runCycle() allocates nothing and
// locks nothing; what it measured is in counters() (and the caller's histograms).
#include <array>
#include <cstdint>
#include <span>

#include "walker/cycle/control_cycle.hpp"
#include "walker/hal/clock.hpp"
#include "walker/hal/drive_link.hpp"
#include "walker/hal/speed_source.hpp"
#include "walker/hal/witmotion_imu.hpp"

namespace walker::app {

struct LoopDevices {
  hal::Clock& clock;  // the loop's time base: monotonic, or the simulation's virtual clock
  hal::WitMotionImu& imu;
  hal::SpeedSource& speed;
  hal::DriveLink& drives;
};

struct LoopOptions {
  double rate_hz = 100.0;
  /// Compute time beyond the period counts as an overrun (real time only: on a virtual clock
  /// the machine's speed must not change what the walker does).
  bool compute_overruns = true;
};

struct LoopCounters {
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;           // cycles late by > 1 period or computing > 1 period
  std::uint64_t skipped_deadlines = 0;  // deadlines dropped after an overrun
  std::uint64_t imu_samples = 0;
  int max_imu_per_cycle = 0;
  std::uint64_t imu_out_of_order = 0;  // a sample stamped earlier than the one before it
  std::uint64_t speed_updates = 0;     // cycles with a newer patient speed
  std::uint64_t pose_updates = 0;      // cycles with a newer robot pose
  std::uint64_t write_failures = 0;
  std::int64_t max_lateness_ns = 0;
  std::int64_t max_compute_ns = 0;
  std::uint64_t max_compute_cycle = 0;  // which cycle it was (0 = the first)
  std::int64_t last_lateness_ns = 0;
  std::int64_t last_compute_ns = 0;
  std::uint64_t injected_overruns = 0;  // cycles made to compute past their period (overrunFor)
};

class ControlLoop {
 public:
  /// `timer` measures compute time (always a real clock; the loop's may be virtual).
  ControlLoop(const LoopDevices& devices, cycle::ControlCycle& cycle, hal::Clock& timer,
              const LoopOptions& options);
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  /// One period (see above). `command` is the operator's (kNone mostly); `psr` new τ, k.
  const cycle::CycleOutput& runCycle(control::OperatorCommand command,
                                     const predict::PsrParameters* psr = nullptr) noexcept;

  /// Fault injection (`walkerctl inject overrun N`, docs/daemon.md): the next `cycles` cycles
  /// spin on the timer, after their work, until they have computed for longer than a period,
  /// so that the overrun policy above detects them as it would a slow cycle. Real time only
  /// (with compute_overruns); replaces what was still pending. Allocation-free.
  void overrunFor(std::uint32_t cycles) noexcept { overruns_pending_ = cycles; }
  const LoopCounters& counters() const noexcept { return counters_; }
  std::int64_t periodNs() const noexcept { return period_ns_; }
  /// The deadline of the next cycle.
  std::int64_t nextDeadlineNs() const noexcept { return deadline_; }
  const cycle::ControlCycle& cycle() const noexcept { return cycle_; }
  /// The raw IMU samples the last cycle drained, oldest first, as they arrived (the
  /// recording's /walker/imu; valid until the next runCycle()).
  std::span<const msg::ImuSample> imuSamples() const noexcept { return in_.imu; }
  const LoopDevices& devices() const noexcept { return d_; }

 private:
  void spinPastThePeriod(std::int64_t work_start) noexcept;

  LoopDevices d_;
  cycle::ControlCycle& cycle_;
  hal::Clock& timer_;
  LoopOptions options_;
  std::int64_t period_ns_;
  std::int64_t deadline_ = 0;
  bool started_ = false;
  bool overrun_ = false;  // the previous cycle overran: the supervisor hears of it now
  std::uint32_t overruns_pending_ = 0;
  cycle::CycleInput in_;
  msg::PatientSpeedSample speed_{cycle::kNeverNs, Vec3::Zero()};
  msg::RobotPoseSample pose_{cycle::kNeverNs, Vec3::Zero(), Vec3::Zero()};
  std::array<msg::ImuSample, cycle::kMaxImuPerCycle> imu_{};
  std::int64_t last_imu_ns_ = cycle::kNeverNs;
  LoopCounters counters_;
};

/// The cycle's view of the drives and the bus (hal::DriveLink's report and counters).
cycle::DriveInput driveInput(const hal::DriveLink& drives) noexcept;

}  // namespace walker::app
