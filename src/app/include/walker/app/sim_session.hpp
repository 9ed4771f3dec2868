#pragma once
// A run of walkerd's control cycle on the in-process simulated walker (SPEC §9): the simulated
// HAL's wires (WitMotion bytes, speed datagrams, SLCAN) behind the same WitMotionImu,
// UdpSpeedSource, SlcanBus and DriveLink the daemon opens on a real walker, the same
// ControlLoop and ControlCycle, on the simulation's virtual clock — faster than real time and
// bit-for-bit reproducible. `walkerctl scenario`, the active-training repetitions and
// `walkerd --sim` are all this.
//
// Beside the daemon it adds what only a simulation has: a sim::TruthObserver that scores the run
// against the simulator's truth (written as FILE.truth.csv next to the telemetry FILE), and a
// start script — arm, then the start mode as soon as the inputs are fresh — standing in for the
// operator. Everything off the real-time path (telemetry files, PSR re-estimation) runs on the
// caller's thread between cycles, so nothing depends on thread timing.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "walker/app/control_loop.hpp"
#include "walker/app/cycle_setup.hpp"
#include "walker/app/walker_config.hpp"
#include "walker/sim/truth_observer.hpp"

namespace walker::hal {
class SimHal;
class SlcanBus;
}  // namespace walker::hal

namespace walker::app {

class TelemetryFileWriter;
struct RecordedCase;

struct SessionEvent {
  enum class Kind : std::uint8_t { kTransition, kRefused, kFallOnset, kLearned };
  Kind kind = Kind::kTransition;
  double t_s = 0.0;
  control::Transition transition;
  control::OperatorCommand command = control::OperatorCommand::kNone;
  control::CommandResult result = control::CommandResult::kNone;
  control::Cause refused_by = control::Cause::kNone;
};
/// One line for the operator: "12.34 s  TRACK -> FALL_GUARD (fall predicted)".
std::string describe(const SessionEvent& e);

using CycleCallback = std::function<void(const cycle::CycleOutput&, const sim::TruthRecord&)>;

struct SimSessionOptions {
  CycleOptions cycle;
  /// Armed and entered at the start (as soon as the inputs are fresh); kIdle: left idle.
  control::Mode start = control::Mode::kTrack;
  std::string telemetry_file;  // "" = none; the truth goes to truthPathFor(telemetry_file)
  double settle_s = 5.0;       // the tracking figures skip this much
  bool reestimate_psr = true;  // τ, k re-estimated (synchronously) as the daemon does
  control::MpcQpObserver* qp_observer = nullptr;  // every QP the MPC solves (not real-time)
  /// Measures the loop's compute time (nullptr: CLOCK_MONOTONIC, as the daemon does). The soak
  /// can time in thread CPU time instead, which a preempting neighbour does not inflate.
  hal::Clock* compute_timer = nullptr;
  /// [sim.playback]'s trial, for the recording's metadata (walkerd --sim); nullptr: none.
  const RecordedCase* playback = nullptr;
  /// After every cycle, with the daemon's output and the simulator's truth (scenario figures).
  CycleCallback on_cycle;
};

/// FILE.csv / FILE.wtl → FILE.truth.csv.
std::string truthPathFor(const std::string& telemetry_file);

class SimSession {
 public:
  /// Throws ConfigError / FallModelError / std::invalid_argument naming what is unusable.
  SimSession(const WalkerConfig& config, const std::string& config_path,
             const SimSessionOptions& options);
  ~SimSession();
  SimSession(const SimSession&) = delete;
  SimSession& operator=(const SimSession&) = delete;

  /// One control period with an operator command. False once the simulation has failed.
  bool step(control::OperatorCommand command = control::OperatorCommand::kNone);
  /// Runs for `seconds` of simulated time, stopping early if the simulation fails.
  void run(double seconds);
  /// Ends the session as the daemon ends on SIGTERM: the controlled stop (brake, release the
  /// forces), run until the forces are released (or `limit_s` passes). False if it did not.
  bool stop(double limit_s = 10.0);
  /// Flushes and closes the telemetry files; throws std::runtime_error naming a file that could
  /// not be written.
  void finish();

  sim::RunSummary summary() const;
  const std::vector<SessionEvent>& events() const noexcept { return events_; }
  /// Replaces SimSessionOptions::on_cycle.
  void setCycleObserver(CycleCallback f) { options_.on_cycle = std::move(f); }
  /// Why the start script gave up ("" when it did not).
  const std::string& startError() const noexcept { return start_error_; }
  const cycle::CycleOutput& output() const noexcept { return loop_->cycle().output(); }
  cycle::ControlCycle& cycle() noexcept { return *cycle_; }
  ControlLoop& loop() noexcept { return *loop_; }
  hal::SimHal& hal() noexcept { return *hal_; }
  const sim::SimulatedWalker& walker() const noexcept;
  const hal::WitMotionImu& imu() const noexcept { return *imu_; }
  const hal::UdpSpeedSource& speed() const noexcept { return *speed_; }
  const hal::DriveLink& drives() const noexcept { return *drives_; }
  /// The telemetry file being written (nullptr: none, or after finish()): walkerd --sim's
  /// control thread adds its commands and marks to it (TelemetryFileWriter::note is
  /// thread-safe).
  TelemetryFileWriter* telemetry() noexcept;
  double periodS() const noexcept { return cycle_->periodS(); }

 private:
  struct Pipeline;  // telemetry files and PSR re-estimation, between cycles
  control::OperatorCommand startCommand() noexcept;
  void afterCycle(const cycle::CycleOutput& out, control::OperatorCommand sent);

  SimSessionOptions options_;
  std::unique_ptr<path::Path> patient_path_;  // what a leading patient walks
  std::unique_ptr<hal::SimHal> hal_;
  std::unique_ptr<hal::WitMotionImu> imu_;
  std::unique_ptr<hal::UdpSpeedSource> speed_;
  std::unique_ptr<hal::SlcanBus> bus_;
  std::unique_ptr<hal::DriveLink> drives_;
  std::unique_ptr<cycle::ControlCycle> cycle_;
  hal::MonotonicClock timer_;
  std::unique_ptr<ControlLoop> loop_;
  std::unique_ptr<sim::TruthObserver> observer_;
  std::unique_ptr<Pipeline> pipeline_;
  std::vector<SessionEvent> events_;
  enum class Start : std::uint8_t { kArming, kEntering, kDone } start_ = Start::kArming;
  std::string start_error_;
  bool failed_ = false;
};

}  // namespace walker::app
