#pragma once
// Everything the real-time loop and the daemon's other threads share (SPEC §2): fixed-capacity
// lock-free queues and sequence locks only. The loop is the single producer of records, events,
// status and command replies; the control socket's thread the single producer of commands; the
// main thread (signals, reloads) writes the stop flag and the reloaded supervisor parameters.
// Nothing here blocks the loop: a full queue drops (and counts) what does not fit.
#include <atomic>
#include <cstdint>

#include "status.hpp"
#include "walker/app/sim_session.hpp"
#include "walker/control/supervisor.hpp"
#include "walker/telemetry/telemetry_record.hpp"
#include "walker/util/seqlock.hpp"
#include "walker/util/spsc_queue.hpp"

namespace walker::daemon {

/// A fault injected for a test (docs/daemon.md, "Fault injection"; daemon.fault_injection):
/// handed to the loop on the command queue, applied before the cycle it arrives in.
struct Injection {
  enum class Kind : std::uint8_t {
    kNone,
    kQpFailure,  // the next `cycles` MPC solves fail (MpcController::failNextSolves)
    kOverrun,    // the next `cycles` cycles compute past their period (ControlLoop::overrunFor)
  };
  Kind kind = Kind::kNone;
  std::uint32_t cycles = 0;
};

/// An operator command (or an injection) with the number its reply will carry.
struct CommandRequest {
  CommandRequest() = default;
  CommandRequest(std::uint64_t s, control::OperatorCommand c, Injection i = {}) noexcept
      : seq(s), command(c), injection(i) {}
  std::uint64_t seq = 0;
  control::OperatorCommand command = control::OperatorCommand::kNone;
  Injection injection;
};

/// What the loop made of command `seq` (the supervisor's answer; an injection is accepted).
struct CommandReply {
  std::uint64_t seq = 0;
  control::CommandResult result = control::CommandResult::kNone;
  control::Cause refused_by = control::Cause::kNone;
  control::Mode mode = control::Mode::kIdle;
  double t_s = 0.0;  // the cycle that took it (its telemetry t_s)
};

struct Channels {
  util::SpscQueue<telemetry::TelemetryRecord, 1024> records;  // 10 s at 100 Hz
  util::SpscQueue<msg::ImuSample, 4096> imu;  // the raw samples for the recording: 10 s at 400 Hz
  util::SpscQueue<app::SessionEvent, 256> events;
  util::SpscQueue<CommandRequest, 64> commands;
  util::SeqLock<StatusSnapshot> status;
  util::SeqLock<CommandReply> reply;
  util::SeqLock<control::SupervisorParams> supervisor;  // a reload's new limits
  util::SeqLock<predict::PsrParameters> psr;            // the re-estimation's τ, k
  std::atomic<bool> stop{false};                        // SIGTERM / SIGINT / --duration
  std::atomic<bool> finished{false};       // the loop has stopped the walker and returned
  std::atomic<bool> healthy_once{false};   // a cycle with every input fresh: READY=1
  std::atomic<std::uint64_t> cycles{0};    // the watchdog's evidence of life
  std::atomic<std::uint64_t> next_seq{1};  // the control thread's command numbers
  // The telemetry file's records written and lost (a full disk), from the housekeeping thread
  // for `walkerctl status`: a failing file is shown while the walker runs, not only at exit.
  std::atomic<std::uint64_t> telemetry_written{0};
  std::atomic<std::uint64_t> telemetry_lost{0};
  // The recordings folder's files removed to keep it under its quota (housekeeping thread).
  std::atomic<std::uint64_t> recordings_removed{0};
  // The Prometheus textfile's writes and failed writes (metrics_exporter.hpp), from the
  // housekeeping thread for `walkerctl status`; failing: the last write failed.
  std::atomic<std::uint64_t> metrics_written{0};
  std::atomic<std::uint64_t> metrics_failures{0};
  std::atomic<bool> metrics_failing{false};
};

}  // namespace walker::daemon
