#include "cycle_recording.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "walker/app/hal_config.hpp"
#include "walker/app/psr_reestimator.hpp"
#include "walker/app/scenario.hpp"
#include "walker/hal/sim_hal.hpp"
#include "walker/util/seqlock.hpp"

namespace walker::replay {

const char* toString(Wire w) noexcept {
  switch (w) {
    case Wire::kImuRead:
      return "IMU read";
    case Wire::kImuWrite:
      return "IMU write";
    case Wire::kUdpReceive:
      return "UDP receive";
    case Wire::kCanRead:
      return "SLCAN read";
    case Wire::kCanWrite:
      return "SLCAN write";
  }
  return "?";
}

std::pair<std::size_t, std::size_t> Recording::callsIn(Wire w, std::size_t e) const noexcept {
  const auto i = static_cast<std::size_t>(w);
  const std::size_t end = e + 1 < epochs.size() ? epochs[e + 1].first[i] : calls[i].size();
  return {epochs[e].first[i], end};
}

namespace {

constexpr double kStartTimeoutS = 2.0;  // app::SimSession's: the inputs fresh by then

/// Appends every call to the recording and opens an epoch at every sleep. The tee wrappers'
/// overrides are noexcept, as the interfaces demand; the recording's growth may allocate (this
/// is the recorder, not the real-time path), and running out of memory ends the process.
class Tape {
 public:
  Tape(Recording& r, std::int64_t now_ns) : r_(r) { beginEpoch(now_ns, now_ns); }

  void beginEpoch(std::int64_t asked_ns, std::int64_t now_ns) {
    ClockEpoch e;
    e.asked_ns = asked_ns;
    e.now_ns = now_ns;
    for (std::size_t w = 0; w < kWireCount; ++w)
      e.first[w] = r_.calls[w].size();
    r_.epochs.push_back(e);
  }
  void call(Wire w, const hal::IoResult& result, std::span<const std::uint8_t> data,
            const hal::ReceivedDatagram& meta = {}) {
    WireCall c;
    c.result = result;
    c.offset = r_.bytes.size();
    c.size = data.size();
    c.meta = meta;
    r_.bytes.insert(r_.bytes.end(), data.begin(), data.end());
    r_.calls[static_cast<std::size_t>(w)].push_back(c);
  }
  /// What a replay could not reproduce: the clock moving without a sleep, a link leaving the
  /// open state (the replayed links are always open).
  void checkNow(std::int64_t now_ns) noexcept {
    if (now_ns != r_.epochs.back().now_ns && problem_.empty())
      problem_ = "the simulated clock moved within a cycle";
  }
  void checkOpen(hal::DeviceState s, Wire w) noexcept {
    if (s != hal::DeviceState::kOpen && problem_.empty())
      problem_ = std::string("the ") + toString(w) + " link was not open";
  }
  const std::string& problem() const noexcept { return problem_; }

 private:
  Recording& r_;
  std::string problem_;
};

class TeeStream final : public hal::ByteStream {
 public:
  TeeStream(hal::ByteStream& inner, Tape& tape, Wire reads, Wire writes) noexcept
      : inner_(inner), tape_(tape), reads_(reads), writes_(writes) {}
  hal::IoResult read(std::span<std::uint8_t> into) noexcept override {
    const hal::IoResult r = inner_.read(into);
    tape_.call(reads_, r, into.first(r.ok() ? std::min(r.bytes, into.size()) : 0));
    return r;
  }
  hal::IoResult write(std::span<const std::uint8_t> bytes) noexcept override {
    const hal::IoResult r = inner_.write(bytes);
    tape_.call(writes_, r, bytes);
    return r;
  }
  hal::DeviceState state() const noexcept override {
    const hal::DeviceState s = inner_.state();
    tape_.checkOpen(s, reads_);
    return s;
  }
  void service(std::int64_t now_ns) noexcept override { inner_.service(now_ns); }

 private:
  hal::ByteStream& inner_;
  Tape& tape_;
  Wire reads_, writes_;
};

class TeeDatagrams final : public hal::DatagramChannel {
 public:
  TeeDatagrams(hal::DatagramChannel& inner, Tape& tape) noexcept : inner_(inner), tape_(tape) {}
  hal::IoResult receive(std::span<std::uint8_t> into,
                        hal::ReceivedDatagram& meta) noexcept override {
    const hal::IoResult r = inner_.receive(into, meta);
    tape_.call(Wire::kUdpReceive, r, into.first(r.ok() ? std::min(r.bytes, into.size()) : 0), meta);
    return r;
  }

 private:
  hal::DatagramChannel& inner_;
  Tape& tape_;
};

class TeeClock final : public hal::Clock {
 public:
  TeeClock(hal::Clock& inner, Tape& tape) noexcept : inner_(inner), tape_(tape) {}
  std::int64_t nowNs() noexcept override {
    const std::int64_t t = inner_.nowNs();
    tape_.checkNow(t);
    return t;
  }
  void sleepUntil(std::int64_t deadline_ns) noexcept override {
    inner_.sleepUntil(deadline_ns);
    tape_.beginEpoch(deadline_ns, inner_.nowNs());
  }

 private:
  hal::Clock& inner_;
  Tape& tape_;
};

/// app::SimSession's start script, standing in for the operator: arm, then `track` as soon as
/// the inputs are fresh (a refusal for unhealthy inputs is retried until kStartTimeoutS).
class StartScript {
 public:
  control::OperatorCommand command() const noexcept {
    switch (step_) {
      case Step::kArming:
        return control::OperatorCommand::kArm;
      case Step::kEntering:
        return control::OperatorCommand::kTrack;
      case Step::kDone:
        break;
    }
    return control::OperatorCommand::kNone;
  }
  /// After the cycle that was given command(); throws when the start is refused for good.
  void after(const control::SupervisorDecision& d, double t_s, const std::string& sequence) {
    if (step_ == Step::kDone) return;
    if (d.command == control::CommandResult::kAccepted) {
      step_ = step_ == Step::kArming ? Step::kEntering : Step::kDone;
    } else if (d.command != control::CommandResult::kUnhealthy || t_s >= kStartTimeoutS) {
      std::string why = control::toString(d.command);
      if (d.refused_by != control::Cause::kNone)
        why += std::string(" (") + control::toString(d.refused_by) + ")";
      throw std::runtime_error("sequence " + sequence + ": could not start: " + why);
    }
  }

 private:
  enum class Step : std::uint8_t { kArming, kEntering, kDone } step_ = Step::kArming;
};

}  // namespace

Recording recordSequence(const std::string& config_path, const SequenceSpec& spec) {
  Recording r;
  r.name = spec.name;
  r.config = app::loadConfig(config_path, spec.overrides);
  r.config_path = config_path;
  const app::WalkerConfig& c = r.config;

  // The simulated walker as app::SimSession builds it.
  std::unique_ptr<path::Path> patient_path;
  if (c.sim.patient.leading) patient_path = app::makePath(c.path);
  hal::SimHal sim(c.sim, c.walkersim.devices, app::simulatedUdpAuthenticator(c.hal.udp),
                  patient_path.get());

  Tape tape(r, sim.clock().nowNs());
  TeeClock clock(sim.clock(), tape);
  TeeStream imu(sim.imu(), tape, Wire::kImuRead, Wire::kImuWrite);
  TeeDatagrams udp(sim.udp(), tape);
  TeeStream can(sim.can(), tape, Wire::kCanRead, Wire::kCanWrite);
  LoopRig rig(c, config_path, RigWires{clock, imu, udp, can});

  // τ, k re-estimated between cycles on this thread, as app::SimSession does.
  util::SeqLock<predict::PsrParameters> psr_out;
  app::PsrReestimator reestimator(app::psrReestimatorOptions(c.psr, c.loop.rate_hz), psr_out);
  std::optional<predict::PsrParameters> psr_new;

  StartScript start;
  const long cycles = std::lround(spec.seconds * c.loop.rate_hz);
  r.cycles.reserve(static_cast<std::size_t>(std::max(cycles, 0L)));
  for (long k = 0; k < cycles; ++k) {
    RecordedCycle rc;
    rc.command = start.command();
    rc.psr = psr_new;
    const cycle::CycleOutput& out = rig.loop().runCycle(rc.command, rc.psr ? &*rc.psr : nullptr);
    rc.epoch = r.epochs.size() - 1;
    rc.record = out.record;
    if (const std::string& e = sim.devices().walker().error(); !e.empty())
      throw std::runtime_error("sequence " + spec.name + ": the simulation failed: " + e);
    if (!tape.problem().empty())
      throw std::runtime_error("sequence " + spec.name + ": cannot be replayed: " + tape.problem());
    start.after(out.decision, out.record.t_s, spec.name);
    r.cycles.push_back(rc);

    reestimator.publish(out.record);
    psr_new.reset();
    predict::PsrParameters p;
    if (reestimator.estimateNowIfDue() && psr_out.tryLoad(p)) psr_new = p;
  }
  r.tally = tallyOf(rig);
  return r;
}

std::vector<SequenceSpec> benchmarkSequences() {
  const std::string mpc = "control.track_controller=\"mpc\"";
  SequenceSpec ellipse{"ellipse", app::findScenario("ellipse").overrides, 60.0};
  ellipse.overrides.push_back(mpc);
  SequenceSpec fall{"fall", app::findScenario("fall").overrides, 45.0};
  fall.overrides.insert(fall.overrides.end(), {mpc, "sim.seed=2"});
  return {ellipse, fall};
}

SequenceSpec benchmarkSequence(const std::string& name) {
  for (SequenceSpec& s : benchmarkSequences())
    if (s.name == name) return s;
  throw std::invalid_argument("no benchmark sequence \"" + name + "\" (known: ellipse, fall)");
}

}  // namespace walker::replay
