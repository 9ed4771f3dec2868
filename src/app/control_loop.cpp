#include "walker/app/control_loop.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace walker::app {

cycle::DriveInput driveInput(const hal::DriveLink& drives) noexcept {
  const hal::DriveReport& r = drives.report();
  cycle::DriveInput in;
  in.wheel_speed_mps = r.wheel_speed_mps;
  in.feedback_ns = r.feedback_t_ns < 0 ? cycle::kNeverNs : r.feedback_t_ns;
  in.state = r.status_t_ns < 0 ? 0 : static_cast<std::uint8_t>(r.status.state);
  in.faults = r.status_t_ns < 0 ? 0 : r.status.faults;
  in.fault_frames = drives.stats().faults;
  const hal::BusState bus = drives.bus().busState();
  in.bus_ok = bus != hal::BusState::kBusOff && bus != hal::BusState::kDown;
  return in;
}

ControlLoop::ControlLoop(const LoopDevices& devices, cycle::ControlCycle& cycle, hal::Clock& timer,
                         const LoopOptions& options)
    : d_(devices),
      cycle_(cycle),
      timer_(timer),
      options_(options),
      period_ns_(std::llround(1e9 / options.rate_hz)) {
  if (!(options.rate_hz > 0.0) || !std::isfinite(options.rate_hz))
    throw std::invalid_argument("loop.rate_hz must be > 0");
}

void ControlLoop::spinPastThePeriod(std::int64_t work_start) noexcept {
  // A tenth of a period beyond it: the overrun is unambiguous, the next deadline is skipped.
  const std::int64_t until = work_start + period_ns_ + period_ns_ / 10;
  while (timer_.nowNs() < until) {
  }
  --overruns_pending_;
  ++counters_.injected_overruns;
}

const cycle::CycleOutput& ControlLoop::runCycle(control::OperatorCommand command,
                                                const predict::PsrParameters* psr) noexcept {
  if (!started_) {
    deadline_ = d_.clock.nowNs();
    started_ = true;
  }
  d_.clock.sleepUntil(deadline_);
  const std::int64_t wake = d_.clock.nowNs();
  const std::int64_t work_start = timer_.nowNs();
  const std::int64_t lateness = wake - deadline_;

  // 1. IMU: everything since the last cycle (~4 samples at 400 Hz / 100 Hz).
  const std::size_t n = d_.imu.read(imu_);
  counters_.imu_samples += n;
  counters_.max_imu_per_cycle = std::max(counters_.max_imu_per_cycle, static_cast<int>(n));
  for (std::size_t i = 0; i < n; ++i) {
    if (last_imu_ns_ != cycle::kNeverNs && imu_[i].t_ns < last_imu_ns_)
      ++counters_.imu_out_of_order;
    last_imu_ns_ = imu_[i].t_ns;
  }
  // 2. UDP: the newest patient speed and robot pose (older ones stay as they were). On devices
  // the receiver thread has already checked them: this is one wait-free copy.
  const hal::SpeedUpdate u = d_.speed.read(speed_, pose_);
  counters_.speed_updates += u.patient_speed ? 1 : 0;
  counters_.pose_updates += u.robot_pose ? 1 : 0;
  // 3. CAN: drive feedback, status, faults.
  d_.drives.drain();

  in_.deadline_ns = deadline_;
  in_.now_ns = d_.clock.nowNs();
  in_.imu = std::span<const msg::ImuSample>(imu_.data(), n);
  in_.speed = speed_;
  in_.pose = pose_;
  in_.drives = driveInput(d_.drives);
  in_.link_errors.imu_checksum = d_.imu.decoder().checksum_errors;
  // The sensors' own CRC errors only: forged and unauthenticated datagrams are an attack
  // counter, never the storm that stops the walker (hal/speed_datagram_filter.hpp).
  in_.link_errors.udp_corrupt = d_.speed.stats().sensor_checksum_errors;
  in_.link_errors.can_error_frames = d_.drives.bus().stats().error_frames;
  in_.command = command;
  in_.overrun = overrun_;
  in_.psr = psr;
  const cycle::CycleOutput& out = cycle_.step(in_);  // 4.–6., 8.

  // 7. CAN: force command + heartbeat.
  if (d_.drives.write(out.force_n, static_cast<std::uint8_t>(out.decision.mode), out.enable) !=
      hal::IoStatus::kOk)
    ++counters_.write_failures;
  d_.drives.bus().service(d_.clock.nowNs());

  if (overruns_pending_ > 0) spinPastThePeriod(work_start);

  // Timing and the overrun policy.
  const std::int64_t compute = timer_.nowNs() - work_start;
  counters_.last_lateness_ns = lateness;
  counters_.last_compute_ns = compute;
  counters_.max_lateness_ns = std::max(counters_.max_lateness_ns, lateness);
  if (compute > counters_.max_compute_ns) {
    counters_.max_compute_ns = compute;
    counters_.max_compute_cycle = counters_.cycles;
  }
  overrun_ = lateness > period_ns_ || (options_.compute_overruns && compute > period_ns_);
  counters_.overruns += overrun_ ? 1 : 0;
  deadline_ += period_ns_;
  const std::int64_t now = d_.clock.nowNs();
  if (now > deadline_) {  // skip what cannot be made up: the next deadline still ahead
    const std::int64_t missed = (now - deadline_) / period_ns_ + 1;
    deadline_ += missed * period_ns_;
    counters_.skipped_deadlines += static_cast<std::uint64_t>(missed);
  }
  ++counters_.cycles;
  return out;
}

}  // namespace walker::app
