#pragma once
// Shared by bench_qp.cpp and bench_mpc.cpp: the closed-loop recorder that times the MPC and its
// QPs where they happen, in the simulator (timing samples and their percentiles: call_times.hpp).
#include <memory>
#include <string>
#include <vector>

#include "call_times.hpp"
#include "walker/app/walker_config.hpp"
#include "walker/control/mpc_controller.hpp"
#include "walker/sim/simulated_walker.hpp"

namespace walker::bench {

/// The MPC on the simulated walker, configured by the defaults plus "key=value" overrides.
struct MpcRig {
  explicit MpcRig(const std::vector<std::string>& overrides);
  app::WalkerConfig config;
  model::RobotModel model;
  control::MpcController mpc;
  std::unique_ptr<path::Path> path;
  sim::SimulatedWalker walker;
};

/// What one closed-loop run measured, per control cycle from `from_s` on.
struct LoopTimes {
  Samples update;  // MpcController::update(): reference + QP build + solve (+ warm shift)
  Samples warm;    // the same QP solved again from the controller's warm start
  Samples cold;    // ... and cold
  double warm_iterations = 0.0;  // mean
  double cold_iterations = 0.0;
  int max_warm_iterations = 0;
  int max_active = 0;
  double mean_active = 0.0;
  int n = 0;
  int m = 0;
  long failures = 0;
};

/// Runs the MPC on the simulated walker (default configuration + `overrides`, ellipse at the
/// default pace unless overridden) for `seconds`; times every cycle from `from_s` on.
LoopTimes timeClosedLoop(const std::vector<std::string>& overrides, double seconds, double from_s);

/// The acceptance conditions of issue 3: mass +20 %, COG offset doubled.
std::vector<std::string> mismatchOverrides();

}  // namespace walker::bench
