#pragma once
// The soak (make soak, docs/soak.md): walkerd's own loop — the LoopRunner and Channels of
// src/walkerd around a SimSession, exactly as `walkerd --sim --fast` runs them — for many
// simulated hours, with an operator script (arm, track or active training, stop or disarm,
// reset-fault after a SAFE_STOP) and a fault started at the simulated HAL's boundary every few
// simulated minutes (hal::SimFaultInjector). Commands go through the daemon's command queue,
// counters are read from its status snapshot (what `walkerctl status` shows). Single-threaded
// and on the simulation's virtual clock, so the verdict depends only on the seed and the
// configuration, never on how busy the machine is; compute time is measured and reported.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "walker/app/walker_config.hpp"
#include "walker/control/mode.hpp"
#include "walker/control/supervisor.hpp"
#include "walker/hal/sim_fault_injector.hpp"

namespace walker::soak {

struct SoakOptions {
  double simulated_s = 24.0 * 3600.0;
  double fault_every_s = 180.0;  // mean spacing of the faults (each drawn in [0.5, 1.5] of it)
  std::uint64_t seed = 1;        // the operator's and the faults' draws
  double warmup_s = 3600.0;      // memory is judged from the RSS after this much
  std::int64_t max_rss_growth_kib = 1024;
  std::int64_t max_overruns = -1;  // -1: compute-budget overruns are reported, not judged
  double report_every_s = 3600.0;  // an RSS sample (and a progress line) this often
  bool progress = true;            // a line on stderr at every sample
  bool cpu_time = false;           // compute time in thread CPU time, not CLOCK_MONOTONIC
};

struct RssSample {
  double t_s = 0.0;
  std::int64_t rss_kib = 0;
  double wall_s = 0.0;
};

struct FaultTally {
  std::uint64_t injected = 0;
  std::uint64_t detected = 0;       // the expected counter moved, the expected mode entered
  double max_detection_s = 0.0;     // injection → SAFE_STOP (faults that stop the walker)
  std::uint64_t counter_delta = 0;  // sum of the counter's moves over the injections
};

struct SoakResult {
  double simulated_s = 0.0;
  double wall_s = 0.0;
  std::uint64_t cycles = 0;
  double period_s = 0.01;
  std::uint64_t overruns = 0;  // cycles computing longer than the period (the machine's speed)
  std::int64_t max_compute_ns = 0, p50_compute_ns = 0, p99_compute_ns = 0, p999_compute_ns = 0;
  std::vector<RssSample> rss;       // start, every report_every_s, end
  std::int64_t rss_growth_kib = 0;  // end − the sample at warmup_s
  std::array<FaultTally, hal::kInjectedFaultCount> faults{};
  std::array<std::uint64_t, control::kModeCount> mode_entries{};
  std::array<std::uint64_t, control::kModeCount> mode_cycles{};
  std::array<std::uint64_t, control::kCauseCount> transitions{};  // the daemon's, by cause
  std::uint64_t sessions = 0;                                     // accepted track/active starts
  std::uint64_t resets = 0;                                       // accepted reset-fault
  std::uint64_t refusals = 0;        // commands refused (unhealthy right after a fault, …)
  std::uint64_t events_dropped = 0;  // the daemon's event queue (never, when drained)
  double max_force_n = 0.0, max_force_step_n = 0.0;  // over every cycle
  std::vector<std::string> failures;                 // each check that failed, with its time
  bool ok() const noexcept { return failures.empty(); }
};

/// Runs the soak. Throws what SimSession throws for an unusable configuration.
SoakResult runSoak(const app::WalkerConfig& config, const std::string& config_path,
                   const SoakOptions& options);

/// The report: a JSON document and the human-readable summary.
std::string reportJson(const SoakResult& r, const SoakOptions& o);
std::string reportText(const SoakResult& r, const SoakOptions& o);

}  // namespace walker::soak
