#include "loop_runner.hpp"

#include <cmath>

namespace walker::daemon {

LoopRunner::LoopRunner(Channels& channels, cycle::ControlCycle& cycle, double rate_hz,
                       std::uint64_t max_cycles, double stop_limit_s) noexcept
    : ch_(channels),
      cycle_(cycle),
      max_cycles_(max_cycles),
      stop_limit_cycles_(static_cast<std::uint64_t>(std::llround(stop_limit_s * rate_hz))),
      supervisor_version_(channels.supervisor.version()),
      psr_version_(channels.psr.version()) {}

namespace {

void apply(const Injection& i, app::ControlLoop& loop, cycle::ControlCycle& cycle) noexcept {
  switch (i.kind) {
    case Injection::Kind::kQpFailure:
      cycle.mpc().failNextSolves(i.cycles);
      break;
    case Injection::Kind::kOverrun:
      loop.overrunFor(i.cycles);
      break;
    case Injection::Kind::kNone:
      break;
  }
}

}  // namespace

control::OperatorCommand LoopRunner::before(app::ControlLoop& loop) noexcept {
  pending_seq_ = 0;
  pending_injection_ = false;
  pending_ = control::OperatorCommand::kNone;
  control::SupervisorParams p;
  std::uint64_t version = 0;
  if (ch_.supervisor.version() != supervisor_version_ && ch_.supervisor.tryLoad(p, &version)) {
    cycle_.supervisor().setParams(p);  // a reload: new timeouts and limits, the mode kept
    supervisor_version_ = version;
  }
  const bool duration_over = max_cycles_ > 0 && cycles_ >= max_cycles_;
  if (!shutdown_sent_ && (duration_over || ch_.stop.load(std::memory_order_relaxed))) {
    shutdown_sent_ = true;
    shutdown_at_ = cycles_;
    pending_ = control::OperatorCommand::kShutdown;
    return pending_;
  }
  CommandRequest r;
  if (ch_.commands.tryPop(r)) {
    pending_seq_ = r.seq;
    pending_ = r.command;
    pending_injection_ = r.injection.kind != Injection::Kind::kNone;
    apply(r.injection, loop, cycle_);
  }
  return pending_;
}

const predict::PsrParameters* LoopRunner::psrUpdate() noexcept {
  if (ch_.psr.version() == psr_version_) return nullptr;
  std::uint64_t version = 0;
  if (!ch_.psr.tryLoad(psr_, &version)) return nullptr;  // a store in progress: next cycle
  psr_version_ = version;
  return &psr_;
}

void LoopRunner::event(const app::SessionEvent& e) noexcept {
  if (!ch_.events.tryPush(e)) ++events_dropped_;
}

void LoopRunner::after(const cycle::CycleOutput& out, const app::ControlLoop& loop,
                       bool push_record) noexcept {
  ++cycles_;
  const app::LoopCounters& c = loop.counters();
  lateness_.record(c.last_lateness_ns);
  window_.record(c.last_lateness_ns);
  compute_window_.record(c.last_compute_ns);
  if (cycles_ % kWindowCycles == 0) {
    last_window_ = summarize(window_);
    last_compute_window_ = summarize(compute_window_);
    last_window_end_ = cycles_;
    window_.reset();
    compute_window_.reset();
  }
  compute_.record(c.last_compute_ns);
  if (push_record) {
    ch_.records.tryPush(out.record);  // a full queue counts it (refused())
    for (const msg::ImuSample& sample : loop.imuSamples())
      ch_.imu.tryPush(sample);  // ... and so does the IMU's
  }
  if (recorder_ != nullptr) recorder_->record(out.record);  // memory stores, nothing else

  const control::SupervisorDecision& d = out.decision;
  app::SessionEvent e;
  e.t_s = out.record.t_s;
  if (d.transitioned) {
    status_.recent.push({out.record.t_s, static_cast<std::uint8_t>(d.transition.from),
                         static_cast<std::uint8_t>(d.transition.to),
                         static_cast<std::uint8_t>(d.transition.cause)});
    e.kind = app::SessionEvent::Kind::kTransition;
    e.transition = d.transition;
    event(e);
  }
  if (out.fall_onset) {
    e.kind = app::SessionEvent::Kind::kFallOnset;
    event(e);
  }
  if (out.learning_updated) {
    e.kind = app::SessionEvent::Kind::kLearned;
    event(e);
  }
  if (pending_ != control::OperatorCommand::kNone && d.command != control::CommandResult::kNone &&
      d.command != control::CommandResult::kAccepted) {
    e.kind = app::SessionEvent::Kind::kRefused;
    e.command = pending_;
    e.result = d.command;
    e.refused_by = d.refused_by;
    event(e);
  }
  if (pending_seq_ != 0)
    ch_.reply.store({pending_seq_,
                     pending_injection_ ? control::CommandResult::kAccepted : d.command,
                     d.refused_by, d.mode, out.record.t_s});

  if (cycle_.supervisor().health() == control::Cause::kNone)
    ch_.healthy_once.store(true, std::memory_order_relaxed);
  if (cycles_ % 10 == 0 || d.transitioned) {
    snapshot(status_, out, loop, lateness_, compute_, ch_.records.refused(), events_dropped_);
    status_.lateness_window = last_window_;
    status_.lateness_window_end = last_window_end_;
    status_.compute_window = last_compute_window_;
    ch_.status.store(status_);
  }
  ch_.cycles.store(cycles_, std::memory_order_relaxed);
  if (shutdown_sent_ &&
      (d.phase == control::StopPhase::kReleased || cycles_ - shutdown_at_ > stop_limit_cycles_))
    done_ = true;
}

}  // namespace walker::daemon
