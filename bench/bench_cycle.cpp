// The whole control cycle (SPEC §2 steps 1–8; issue 11: median ≤ 40 µs, p99 ≤ 100 µs): every
// ControlLoop::runCycle() of a recorded closed-loop run, replayed to a fresh loop —
// WitMotion bytes decoded (~4 samples), one fall-predictor push per sample, the speed and pose
// datagrams checked, the SLCAN frames parsed, PSR over 3 axes × the horizon, the supervisor, the
// MPC's reference, QP build and solve, the CAN command and heartbeat encoded and written.
//
// The run is recorded once per process on the simulated walker (tests/harness/
// cycle_recording.hpp: the wires' read() chunks and datagrams, the deadlines, the operator
// commands, the PSR re-estimates) and replayed by tests/harness/cycle_replay.hpp, which
// tests/cycle/test_cycle_replay.cpp proves faithful (the same telemetry, byte for byte). The
// replay's wires cost what the simulated HAL's do (a virtual call and a memcpy per chunk); the
// read()/write() system calls of real devices are not in the figures, and the cycles run back
// to back, so caches are warmer than in the daemon, which sleeps 10 ms between them.
//
// Each repetition builds a fresh loop (untimed), replays the whole sequence and times each
// cycle from the first in TRACK on: p50_us, p99_us, max_us over those cycles (and per mode when
// the sequence has several), the cycles in each mode, and per cycle the mean IMU samples, the
// samples pushed through the fall predictor and the model steps they ran (the shipped model
// steps at 50 Hz: one step per 8 samples, docs/fall_predictor.md), the QP iterations
// (working-set changes; 0 when the unconstrained optimum is feasible), and over_100us, the
// cycles beyond the acceptance's p99 bound. The per-cycle time includes the clock reads
// around it.
//
// BM_WholeCycleRecording (issue 23): the same replay while an MCAP recording is written as the
// daemon writes it — the loop pushes its record and its raw IMU samples into the lock-free
// queues (timed, inside the cycle, as LoopRunner::after() does) and a thread of its own drains
// them into a McapTelemetryWriter (zstd, a chunk per second), as the housekeeping thread does.
// Compared side by side with BM_WholeCycle in one run, it is what recording costs the loop.
//
// Not here: the stages timed apart. ControlLoop::runCycle() drains, steps and writes in one
// call; timing its stages apart would mean a second copy of its body in the benchmark (one that
// could drift from the product) or timing hooks in the product's real-time path. The stages
// alone are in bench_fall.cpp (LSTM step), bench_psr.cpp, bench_mpc.cpp and bench_qp.cpp, and
// bench_protocol.cpp (the codecs).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <exception>
#include <map>
#include <memory>
#include <string>
#include <thread>

#include <atomic>
#include <cstdio>
#include <filesystem>

#include "call_times.hpp"
#include "cycle_replay.hpp"
#include "walker/app/mcap_telemetry.hpp"
#include "walker/control/mode.hpp"
#include "walker/util/spsc_queue.hpp"

namespace walker::bench {

namespace {

using SteadyClock = std::chrono::steady_clock;

/// Each sequence recorded once per process (~0.5 s of simulation), on first use.
const replay::Recording& recording(const std::string& name) {
  static std::map<std::string, std::unique_ptr<replay::Recording>> cache;
  auto& r = cache[name];
  if (!r)
    r = std::make_unique<replay::Recording>(replay::recordSequence(
        std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml", replay::benchmarkSequence(name)));
  return *r;
}

std::size_t firstTrackCycle(const replay::Recording& r) {
  for (std::size_t k = 0; k < r.cycles.size(); ++k)
    if (static_cast<control::Mode>(r.cycles[k].record.mode) == control::Mode::kTrack) return k;
  return r.cycles.size();
}

/// What one replay measured over its timed cycles.
struct CycleFigures {
  Samples all;
  std::array<Samples, control::kModeCount> by_mode;
  double imu_samples = 0.0;  // sums, per cycle once divided
  double fall_pushes = 0.0;  // samples pushed through the fall predictor
  double fall_steps = 0.0;   // model (LSTM + attention) steps they ran
  double qp_iterations = 0.0;
  int max_qp_iterations = 0;
  int over_100us = 0;  // cycles beyond the acceptance's p99 bound
  std::string error;   // the replay diverged: no figures
};

/// The daemon's recording path: the loop's queues and a writer thread draining them to MCAP.
class Recorder {
 public:
  explicit Recorder(const std::string& path)
      : path_(path), writer_(path, app::TelemetryFileOptions{}), thread_([this] { drain(); }) {}
  ~Recorder() {
    stop_.store(true);
    thread_.join();
    writer_.close();
    std::filesystem::remove(path_);
  }
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;
  /// The loop's part (LoopRunner::after()): two lock-free pushes, nothing else.
  void push(const telemetry::TelemetryRecord& r, std::span<const msg::ImuSample> imu) noexcept {
    records_.tryPush(r);
    for (const msg::ImuSample& s : imu)
      imu_.tryPush(s);
  }
  std::uint64_t bytes() const noexcept { return bytes_.load(); }
  std::uint64_t dropped() const noexcept { return records_.refused() + imu_.refused(); }

 private:
  void drain() {
    telemetry::TelemetryRecord r;
    msg::ImuSample s;
    std::uint64_t n = 0;
    for (bool last = false; !last;) {
      last = stop_.load();  // one more pass after the stop: nothing pushed is left behind
      bool busy = false;
      while (imu_.tryPop(s)) {
        writer_.writeImu({&s, 1});
        busy = true;
      }
      while (records_.tryPop(r)) {
        writer_.write(r);
        if (++n % 100 == 0) writer_.flush();  // the housekeeping thread's second
        busy = true;
      }
      bytes_.store(writer_.bytes());
      if (!busy) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  std::string path_;
  app::McapTelemetryWriter writer_;
  util::SpscQueue<telemetry::TelemetryRecord, 1024> records_;
  util::SpscQueue<msg::ImuSample, 4096> imu_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> bytes_{0};
  std::thread thread_;
};

/// Replays `r` on a fresh loop, timing each cycle from `first` on. The replayed cycle's mode
/// and force command are checked against the recording's (outside the timed part).
CycleFigures replayTimed(const replay::Recording& r, std::size_t first,
                         Recorder* recorder = nullptr) {
  CycleFigures f;
  f.all.us.reserve(r.cycles.size());
  for (Samples& s : f.by_mode)
    s.us.reserve(r.cycles.size());
  replay::Replay replay(r, replay::WriteCheck::kDiscard);
  const predict::FallPredictor* fall = replay.rig().cycle().fallPredictor();
  while (replay.replayed() < replay.cycles()) {
    const std::size_t k = replay.replayed();
    if (k < first) {
      replay.runNextCycle();
      continue;
    }
    const predict::FallCounters before =
        fall != nullptr ? fall->counters() : predict::FallCounters{};
    const auto t0 = SteadyClock::now();
    const cycle::CycleOutput& out = replay.runNextCycle();
    if (recorder != nullptr) recorder->push(out.record, replay.rig().loop().imuSamples());
    const auto t1 = SteadyClock::now();
    const double us = std::chrono::duration<double, std::micro>(t1 - t0).count();

    const telemetry::TelemetryRecord& recorded = r.cycles[k].record;
    if (out.record.mode != recorded.mode || out.record.force_command != recorded.force_command) {
      f.error = r.name + ": the replay left the recording at cycle " + std::to_string(k);
      return f;
    }
    f.over_100us += us > 100.0 ? 1 : 0;
    f.all.add(us);
    f.by_mode[out.record.mode].add(us);
    f.imu_samples += out.record.imu_samples;
    if (fall != nullptr) {
      f.fall_pushes += static_cast<double>(fall->counters().samples - before.samples);
      f.fall_steps += static_cast<double>(fall->counters().steps - before.steps);
    }
    f.qp_iterations += out.record.solver_iterations;
    f.max_qp_iterations = std::max<int>(f.max_qp_iterations, out.record.solver_iterations);
  }
  if (const replay::ReplayDivergence& d = replay.hal().finish(); !d.none())
    f.error = r.name + ": the replay diverged: " + d.describe();
  else if (replay::tallyOf(replay.rig()) != r.tally)
    f.error = r.name + ": the replay's link counters differ from the recording's";
  return f;
}

void BM_WholeCycle(benchmark::State& state, const std::string& sequence, bool record = false) {
  const replay::Recording* r = nullptr;
  try {
    r = &recording(sequence);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  const std::size_t first = firstTrackCycle(*r);
  // Under SCHED_FIFO (chrt), the kernel suspends a task that has run sched_rt_runtime_us
  // (950 ms) of a sched_rt_period_us (1 s) for the rest of that second: replays back to back
  // would have one cycle "take" ~50 ms. The daemon, asleep between its cycles, never gets near
  // it; a pause between replays (untimed) keeps it out of the figures here too.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  for (auto _ : state) {
    std::unique_ptr<Recorder> recorder;
    if (record)
      recorder = std::make_unique<Recorder>(
          (std::filesystem::temp_directory_path() / ("bench_cycle_" + sequence + ".mcap"))
              .string());
    const CycleFigures f = replayTimed(*r, first, recorder.get());
    if (recorder) {
      state.counters["queue_refused"] = static_cast<double>(recorder->dropped());
      recorder.reset();  // joins the writer: untimed
    }
    if (!f.error.empty() || f.all.us.empty()) {
      state.SkipWithError(f.error.empty() ? "no cycle in TRACK" : f.error.c_str());
      break;
    }
    const auto n = static_cast<double>(f.all.us.size());
    state.SetIterationTime(f.all.mean() * 1e-6);
    report(state, "", f.all);
    state.counters["cycles"] = n;
    state.counters["over_100us"] = f.over_100us;
    state.counters["first_cycle"] = static_cast<double>(first);
    state.counters["imu_per_cycle"] = f.imu_samples / n;
    state.counters["fall_pushes_per_cycle"] = f.fall_pushes / n;
    state.counters["fall_steps_per_cycle"] = f.fall_steps / n;
    state.counters["qp_iter_per_cycle"] = f.qp_iterations / n;
    state.counters["qp_iter_max"] = f.max_qp_iterations;
    std::string label;
    int modes = 0;
    for (const Samples& s : f.by_mode)
      modes += s.us.empty() ? 0 : 1;
    for (std::size_t m = 0; m < control::kModeCount; ++m) {
      const Samples& s = f.by_mode[m];
      if (s.us.empty()) continue;
      const std::string name = control::toString(static_cast<control::Mode>(m));
      state.counters["cycles_" + name] = static_cast<double>(s.us.size());
      if (modes > 1) report(state, name + "_", s);
      label += (label.empty() ? "" : " ") + name + ":" + std::to_string(s.us.size());
    }
    state.SetLabel(label);
  }
}

BENCHMARK_CAPTURE(BM_WholeCycle, ellipse, std::string("ellipse"))
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_WholeCycle, fall, std::string("fall"))
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_WholeCycle, ellipse_recording, std::string("ellipse"), true)
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_WholeCycle, fall_recording, std::string("fall"), true)
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace

}  // namespace walker::bench
