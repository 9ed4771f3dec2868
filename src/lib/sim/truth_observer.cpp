#include "walker/sim/truth_observer.hpp"

#include <algorithm>
#include <cmath>

#include "walker/control/mode.hpp"
#include "walker/control/wheel_controller.hpp"

namespace walker::sim {

TruthObserver::TruthObserver(const SimulatedWalker& walker, const path::Path& prescription,
                             double period_s, double settle_s) noexcept
    : walker_(walker), prescription_(prescription), period_s_(period_s), settle_s_(settle_s) {
  s_.settle_s = settle_s;
  s_.event = walker.patient().event();
}

const TruthRecord& TruthObserver::observe(const telemetry::TelemetryRecord& r) noexcept {
  const PlantState& x = walker_.plant().state();
  const Patient& patient = walker_.patient();
  const PatientState& ps = patient.state();
  truth_.t_s = r.t_s;
  truth_.pose = x.pose;
  truth_.velocity = x.velocity;
  truth_.force_applied = x.force;
  truth_.patient_position = ps.trunk_position.head<2>();
  truth_.patient_velocity = patient.measuredVelocity();
  truth_.walking_velocity = patient.walkingVelocity();
  truth_.displacement_m = ps.displacement.norm();
  truth_.patient_speed_limit_mps = ps.speed_limit_mps;
  truth_.patient_phase = static_cast<std::uint8_t>(ps.phase);

  ++s_.cycles;
  if (r.control_status != static_cast<std::uint8_t>(control::ControlStatus::kOk))
    ++s_.invalid_outputs;
  s_.max_force_n = std::max(s_.max_force_n, r.force_command.cwiseAbs().maxCoeff());
  if (!first_)
    s_.max_force_rate_nps = std::max(
        s_.max_force_rate_nps, (r.force_command - last_command_).cwiseAbs().maxCoeff() / period_s_);
  first_ = false;
  last_command_ = r.force_command;
  s_.max_displacement_m = std::max(s_.max_displacement_m, truth_.displacement_m);
  const bool tracking = r.mode == static_cast<std::uint8_t>(control::Mode::kTrack);
  if (!tracking) {
    track_since_s_ = -1.0;
  } else if (track_since_s_ < 0.0) {
    track_since_s_ = r.t_s;
  }
  if (tracking && r.t_s - track_since_s_ >= settle_s_) {
    const path::PathSample d = prescription_.at(r.t_s - track_since_s_);
    const double e = (x.pose.head<2>() - d.pose.head<2>()).norm();
    sum_pos2_ += e * e;
    s_.max_position_error_m = std::max(s_.max_position_error_m, e);
    sum_vel2_ += (x.velocity - d.velocity).cwiseAbs2();
    ++s_.tracking_cycles;
  }
  return truth_;
}

RunSummary TruthObserver::summary() const noexcept {
  RunSummary s = s_;
  s.duration_s = static_cast<double>(s.cycles) * period_s_;
  s.fall = walker_.patient().fall();
  if (s.tracking_cycles > 0) {
    const auto n = static_cast<double>(s.tracking_cycles);
    s.rms_position_error_m = std::sqrt(sum_pos2_ / n);
    s.rms_velocity_error = (sum_vel2_ / n).cwiseSqrt();
  }
  return s;
}

}  // namespace walker::sim
