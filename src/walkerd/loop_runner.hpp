#pragma once
// The real-time side of walkerd around one ControlLoop (real devices) or one SimSession (--sim):
// before each cycle it takes the operator's command (or the shutdown) and any new parameters
// from the other threads; after it, it records the loop's timing into fixed-bucket histograms,
// hands the telemetry record, the cycle's events, the command's answer and — every few cycles —
// a status snapshot to the non-real-time side, all through Channels. Allocation-free, lock-free,
// never blocks, never logs.
#include <cstdint>

#include "channels.hpp"
#include "walker/app/control_loop.hpp"
#include "walker/app/flight_recorder.hpp"
#include "walker/util/histogram.hpp"

namespace walker::daemon {

class LoopRunner {
 public:
  /// `max_cycles` > 0 ends the run (a controlled stop) after that many cycles; `stop_limit_s`
  /// bounds the stop itself.
  LoopRunner(Channels& channels, cycle::ControlCycle& cycle, double rate_hz,
             std::uint64_t max_cycles, double stop_limit_s) noexcept;

  /// Before a cycle: the command to hand the cycle (kNone most of the time). An injection
  /// queued instead is applied to `loop` (and its cycle) here, for this cycle on.
  control::OperatorCommand before(app::ControlLoop& loop) noexcept;
  /// New τ, k since the last cycle, or nullptr.
  const predict::PsrParameters* psrUpdate() noexcept;
  /// After a cycle: timing, record (when `push_record`), events, reply, status.
  void after(const cycle::CycleOutput& out, const app::ControlLoop& loop,
             bool push_record) noexcept;
  /// Each cycle's record also goes to `r` (the crash-proof ring); before the loop starts.
  void setFlightRecorder(app::FlightRecorder* r) noexcept { recorder_ = r; }
  /// The walker has been stopped after a shutdown (or the stop took too long): leave the loop.
  bool done() const noexcept { return done_; }

  const util::LatencyHistogram& lateness() const noexcept { return lateness_; }
  const util::LatencyHistogram& compute() const noexcept { return compute_; }
  static constexpr std::uint64_t kWindowCycles = 1000;

 private:
  void event(const app::SessionEvent& e) noexcept;

  Channels& ch_;
  cycle::ControlCycle& cycle_;
  app::FlightRecorder* recorder_ = nullptr;
  std::uint64_t max_cycles_;
  std::uint64_t stop_limit_cycles_;
  std::uint64_t cycles_ = 0;
  bool shutdown_sent_ = false;
  std::uint64_t shutdown_at_ = 0;
  bool done_ = false;
  std::uint64_t pending_seq_ = 0;   // the command handed to this cycle, 0 = none
  bool pending_injection_ = false;  // ... was an injection (accepted as it was applied)
  control::OperatorCommand pending_ = control::OperatorCommand::kNone;
  std::uint64_t supervisor_version_;
  std::uint64_t psr_version_;
  predict::PsrParameters psr_;
  util::LatencyHistogram lateness_;
  util::LatencyHistogram compute_;
  // The lateness of the last completed window of kWindowCycles cycles: the cumulative figure
  // cannot show a change (a flood starting) once a run is long; a window can.
  util::LatencyHistogram window_;
  util::LatencyHistogram compute_window_;  // the same cycles' compute times
  TimingSummary last_window_;
  TimingSummary last_compute_window_;
  std::uint64_t last_window_end_ = 0;
  StatusSnapshot status_;
  std::uint64_t events_dropped_ = 0;
};

}  // namespace walker::daemon
