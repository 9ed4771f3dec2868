#pragma once
// A wheel controller by itself on the simulated walker's plant, for testing and timing the
// controller alone: the camera's and IR's newest samples in, forces out (zero-order hold), at a
// fixed rate on the virtual clock — no wire protocols, no supervisor, no predictors. The
// daemon's own loop, which every scenario runs, is app::ControlLoop over the simulated HAL
// (app::SimSession); this harness is what measures one controller against the paper's figures
// without the rest in the way.
#include <functional>

#include "walker/control/wheel_controller.hpp"
#include "walker/path/path.hpp"
#include "walker/sim/simulated_walker.hpp"
#include "walker/sim/truth_observer.hpp"

namespace walker::test {

struct HarnessCycle {
  const control::ControllerInput& input;
  const control::ControllerOutput& output;
  const sim::SimulatedWalker& walker;
};

/// Runs `controller` on `walker` following `path` from t = 0 for `seconds`; the figures are
/// sim::RunSummary's (errors after `settle_s`). `each` sees every cycle.
sim::RunSummary runController(sim::SimulatedWalker& walker, control::WheelController& controller,
                              const path::Path& path, double rate_hz, double seconds,
                              double settle_s = 5.0,
                              const std::function<void(const HarnessCycle&)>& each = {});

}  // namespace walker::test
