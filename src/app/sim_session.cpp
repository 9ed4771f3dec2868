#include "walker/app/sim_session.hpp"

#include <cmath>
#include <cstdio>

#include "walker/app/csv_record.hpp"
#include "walker/app/psr_reestimator.hpp"
#include "walker/app/recording_metadata.hpp"
#include "walker/app/telemetry_file.hpp"
#include "walker/hal/sim_hal.hpp"
#include "walker/hal/slcan_bus.hpp"

namespace walker::app {

namespace {
constexpr double kStartTimeoutS = 2.0;  // inputs not fresh by then: the start script gives up
}

std::string describe(const SessionEvent& e) {
  char head[32];
  std::snprintf(head, sizeof head, "%8.2f s  ", e.t_s);
  switch (e.kind) {
    case SessionEvent::Kind::kTransition:
      return std::string(head) + control::toString(e.transition.from) + " -> " +
             control::toString(e.transition.to) + " (" + control::toString(e.transition.cause) +
             ")";
    case SessionEvent::Kind::kRefused: {
      std::string s = std::string(head) + "\"" + control::toString(e.command) +
                      "\" refused: " + control::toString(e.result);
      if (e.refused_by != control::Cause::kNone)
        s += std::string(" (") + control::toString(e.refused_by) + ")";
      return s;
    }
    case SessionEvent::Kind::kFallOnset:
      return std::string(head) + "FALL_PREDICTED (fall alarm raised)";
    case SessionEvent::Kind::kLearned:
      return std::string(head) + "training repetition learned";
  }
  return head;
}

std::string truthPathFor(const std::string& telemetry_file) {
  const auto dot = telemetry_file.find_last_of('.');
  const auto slash = telemetry_file.find_last_of('/');
  const bool has_ext = dot != std::string::npos && (slash == std::string::npos || dot > slash);
  return (has_ext ? telemetry_file.substr(0, dot) : telemetry_file) + ".truth.csv";
}

struct SimSession::Pipeline {
  std::unique_ptr<TelemetryFileWriter> telemetry;
  std::unique_ptr<CsvRecordWriter<sim::TruthRecord>> truth;
  util::SeqLock<predict::PsrParameters> psr_out;
  std::unique_ptr<PsrReestimator> reestimator;
  predict::PsrParameters psr;
  bool psr_new = false;
};

SimSession::SimSession(const WalkerConfig& config, const std::string& config_path,
                       const SimSessionOptions& options)
    : options_(options), pipeline_(std::make_unique<Pipeline>()) {
  if (config.sim.patient.leading) patient_path_ = makePath(config.path);
  // No key file in simulation: the simulated sensors sign with the receiver's per-process key.
  const hal::HmacSha256* auth = simulatedUdpAuthenticator(config.hal.udp);
  hal_ = std::make_unique<hal::SimHal>(config.sim, config.walkersim.devices, auth,
                                       patient_path_.get());
  imu_ = std::make_unique<hal::WitMotionImu>(hal_->imu(), hal_->clock(),
                                             witMotionConfig(config.hal.imu));
  speed_ = std::make_unique<hal::UdpSpeedSource>(hal_->udp(), hal_->clock(),
                                                 udpOptions(config.hal.udp, auth));
  bus_ = std::make_unique<hal::SlcanBus>(hal_->can(), hal::SlcanSettings{});
  if (auto e = bus_->open(hal_->clock()); !e.empty())
    throw std::runtime_error("simulated SLCAN adapter: " + e);
  drives_ = std::make_unique<hal::DriveLink>(*bus_, hal_->clock());
  cycle_ =
      std::make_unique<cycle::ControlCycle>(makeCycleSetup(config, config_path, options.cycle));
  cycle_->mpc().setQpObserver(options.qp_observer);
  LoopOptions lo;
  lo.rate_hz = config.loop.rate_hz;
  lo.compute_overruns = false;  // virtual time: the machine's speed must not change the run
  hal::Clock* timer = options.compute_timer != nullptr ? options.compute_timer : &timer_;
  loop_ = std::make_unique<ControlLoop>(LoopDevices{hal_->clock(), *imu_, *speed_, *drives_},
                                        *cycle_, *timer, lo);
  observer_ = std::make_unique<sim::TruthObserver>(hal_->devices().walker(), cycle_->prescription(),
                                                   cycle_->periodS(), options.settle_s);
  if (!options.telemetry_file.empty()) {
    TelemetryFileOptions to;
    to.metadata = recordingMetadata(config, {"sim", config_path, options.playback});
    pipeline_->telemetry = openTelemetryFile(options.telemetry_file, std::move(to));
    pipeline_->truth =
        std::make_unique<CsvRecordWriter<sim::TruthRecord>>(truthPathFor(options.telemetry_file));
  }
  if (options.reestimate_psr)
    pipeline_->reestimator = std::make_unique<PsrReestimator>(
        psrReestimatorOptions(config.psr, config.loop.rate_hz), pipeline_->psr_out);
  if (options.start == control::Mode::kIdle) start_ = Start::kDone;
}

SimSession::~SimSession() = default;

TelemetryFileWriter* SimSession::telemetry() noexcept {
  return pipeline_->telemetry.get();
}

const sim::SimulatedWalker& SimSession::walker() const noexcept {
  return hal_->devices().walker();
}

control::OperatorCommand SimSession::startCommand() noexcept {
  switch (start_) {
    case Start::kArming:
      return control::OperatorCommand::kArm;
    case Start::kEntering:
      return options_.start == control::Mode::kActive ? control::OperatorCommand::kActive
                                                      : control::OperatorCommand::kTrack;
    case Start::kDone:
      break;
  }
  return control::OperatorCommand::kNone;
}

bool SimSession::step(control::OperatorCommand command) {
  if (failed_) return false;
  const control::OperatorCommand scripted = startCommand();
  const control::OperatorCommand sent =
      command != control::OperatorCommand::kNone ? command : scripted;
  const predict::PsrParameters* psr = pipeline_->psr_new ? &pipeline_->psr : nullptr;
  const cycle::CycleOutput& out = loop_->runCycle(sent, psr);
  pipeline_->psr_new = false;
  if (!walker().error().empty()) {
    failed_ = true;
    return false;
  }
  afterCycle(out, sent);
  return true;
}

void SimSession::afterCycle(const cycle::CycleOutput& out, control::OperatorCommand sent) {
  const control::SupervisorDecision& d = out.decision;
  const double t = out.record.t_s;
  const bool scripted = sent != control::OperatorCommand::kNone && sent == startCommand();
  // The start script, standing in for the operator.
  if (scripted) {
    if (d.command == control::CommandResult::kAccepted) {
      start_ = start_ == Start::kArming ? Start::kEntering : Start::kDone;
    } else if (d.command != control::CommandResult::kUnhealthy || t >= kStartTimeoutS) {
      start_error_ = std::string("could not start: ") + control::toString(d.command);
      if (d.refused_by != control::Cause::kNone)
        start_error_ += std::string(" (") + control::toString(d.refused_by) + ")";
      start_ = Start::kDone;
    }
  }
  auto event = [&](SessionEvent::Kind kind) {
    SessionEvent e;
    e.kind = kind;
    e.t_s = t;
    return e;
  };
  Pipeline& p = *pipeline_;
  const std::size_t events_before = events_.size();
  if (d.transitioned) {
    SessionEvent e = event(SessionEvent::Kind::kTransition);
    e.transition = d.transition;
    events_.push_back(e);
  }
  const bool refused =
      d.command != control::CommandResult::kNone && d.command != control::CommandResult::kAccepted;
  // The start script's retries while the inputs come up are not news.
  const bool retry = scripted && d.command == control::CommandResult::kUnhealthy;
  if (refused && !retry) {
    SessionEvent e = event(SessionEvent::Kind::kRefused);
    e.command = sent;
    e.result = d.command;
    e.refused_by = d.refused_by;
    events_.push_back(e);
  }
  if (out.fall_onset) events_.push_back(event(SessionEvent::Kind::kFallOnset));
  if (out.learning_updated) events_.push_back(event(SessionEvent::Kind::kLearned));

  const sim::TruthRecord& truth = observer_->observe(out.record);
  if (options_.on_cycle) options_.on_cycle(out, truth);
  if (p.telemetry) {
    p.telemetry->writeImu(loop_->imuSamples());
    for (std::size_t i = events_before; i < events_.size(); ++i)
      p.telemetry->writeEvent(events_[i]);
    p.telemetry->write(out.record);
    p.truth->write(truth);
  }
  if (p.reestimator) {
    p.reestimator->publish(out.record);
    if (p.reestimator->estimateNowIfDue()) p.psr_new = p.psr_out.tryLoad(p.psr);
  }
}

void SimSession::run(double seconds) {
  const auto cycles = std::lround(seconds / cycle_->periodS());
  for (long k = 0; k < cycles; ++k)
    if (!step()) break;
}

bool SimSession::stop(double limit_s) {
  if (!step(control::OperatorCommand::kShutdown)) return false;
  const auto cycles = std::lround(limit_s / cycle_->periodS());
  for (long k = 0; k < cycles; ++k) {
    if (output().decision.phase == control::StopPhase::kReleased) return true;
    if (!step()) return false;
  }
  return output().decision.phase == control::StopPhase::kReleased;
}

void SimSession::finish() {
  if (pipeline_->telemetry) {
    pipeline_->telemetry->close();
    pipeline_->truth->close();
    pipeline_->telemetry.reset();
    pipeline_->truth.reset();
  }
}

sim::RunSummary SimSession::summary() const {
  sim::RunSummary s = observer_->summary();
  s.completed = !failed_;
  s.error = walker().error();
  return s;
}

}  // namespace walker::app
