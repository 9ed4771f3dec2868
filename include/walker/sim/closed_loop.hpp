#pragma once
// Closes a wheel controller around the simulated walker at the loop rate, on the virtual clock:
// each cycle takes the newest camera and IR samples, asks the controller for forces, commands
// them (zero-order hold) and advances the simulation one period. Produces one telemetry record
// per cycle and a summary with the figures the acceptance tests quote.
#include <string>

#include "walker/control/wheel_controller.hpp"
#include "walker/path/path.hpp"
#include "walker/sim/simulated_walker.hpp"
#include "walker/telemetry/telemetry_record.hpp"

namespace walker::sim {

struct RunSummary {
  double duration_s = 0.0;
  long cycles = 0;
  bool completed = false;  // false: the simulation stopped with `error`
  std::string error;
  FallRecord fall;
  IncoordinationEvent event;
  double settle_s = 5.0;              // the error figures below skip the first settle_s seconds
  double rms_position_error_m = 0.0;  // planar |p − p_d|
  double max_position_error_m = 0.0;
  Vec3 rms_velocity_error = Vec3::Zero();  // per axis, true ξ vs ẋ_d
  double max_displacement_m = 0.0;
  double max_force_n = 0.0;         // |command|
  double max_force_rate_nps = 0.0;  // |Δcommand| / T
  long invalid_outputs = 0;         // cycles whose controller status was not ok
};

class ClosedLoop {
 public:
  ClosedLoop(SimulatedWalker& walker, control::WheelController& controller, const path::Path& path,
             double rate_hz, double settle_s = 5.0);

  /// Runs for `seconds` of simulated time (stopping early if the simulation fails).
  RunSummary run(double seconds, telemetry::TelemetrySink* sink = nullptr);

 private:
  SimulatedWalker& walker_;
  control::WheelController& controller_;
  const path::Path& path_;
  std::int64_t period_ns_;
  double settle_s_;
};

}  // namespace walker::sim
