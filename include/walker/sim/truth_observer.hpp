#pragma once
// What a scenario measures that the daemon cannot: after every control cycle over the simulated
// walker, the observer reads the simulator's truth (true pose and velocity, applied forces, the
// patient's body and fall) next to the daemon's own telemetry record, keeps the figures the
// acceptance tests quote, and hands out the cycle's TruthRecord (for FILE.truth.csv).
//
// Tracking errors are taken in TRACK mode, `settle_s` after TRACK was entered, against the
// prescription at the time since that entry (its time 0; control/reference_join.hpp).
#include <cstdint>
#include <string>

#include "walker/path/path.hpp"
#include "walker/sim/simulated_walker.hpp"
#include "walker/sim/truth_record.hpp"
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
  double rms_position_error_m = 0.0;  // planar |p − p_ref| (TRACK, after settle_s)
  double max_position_error_m = 0.0;
  Vec3 rms_velocity_error = Vec3::Zero();  // per axis, true ξ vs the reference velocity
  long tracking_cycles = 0;                // cycles the errors were taken over
  double max_displacement_m = 0.0;
  double max_force_n = 0.0;         // |command|
  double max_force_rate_nps = 0.0;  // |Δcommand| / T
  long invalid_outputs = 0;         // cycles whose controller status was not ok
};

class TruthObserver {
 public:
  /// `prescription` is the path TRACK follows (not owned).
  TruthObserver(const SimulatedWalker& walker, const path::Path& prescription, double period_s,
                double settle_s = 5.0) noexcept;

  /// After each cycle, with the record the daemon published for it. Allocation-free.
  const TruthRecord& observe(const telemetry::TelemetryRecord& record) noexcept;
  /// The figures so far (call once the run is over; `completed`/`error` are the caller's).
  RunSummary summary() const noexcept;

 private:
  const SimulatedWalker& walker_;
  const path::Path& prescription_;
  double period_s_;
  double track_since_s_ = -1.0;  // entry into the current TRACK; < 0 outside TRACK
  double settle_s_;
  RunSummary s_;
  double sum_pos2_ = 0.0;
  Vec3 sum_vel2_ = Vec3::Zero();
  Vec4 last_command_ = Vec4::Zero();
  bool first_ = true;
  TruthRecord truth_;
};

}  // namespace walker::sim
