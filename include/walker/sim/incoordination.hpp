#pragma once
// Speed incoordination (paper 000 §3.3): at a random instant the patient's achievable walking
// speed drops — fatigue or weak legs (to 30–60 % of the speed at onset over 0.5–2 s, for the
// rest of the session) — or a stumble occurs (a brief drop to ~10 %, then recovery). The robot
// that keeps following the prescription then pulls away from the patient.
#include <cstdint>
#include <limits>
#include <string>

#include "walker/util/rng.hpp"

namespace walker::sim {

struct IncoordinationParams {
  bool enabled = false;
  double earliest_s = 15.0;  // onset drawn uniformly in [earliest, latest]
  double latest_s = 40.0;
  double stumble_probability = 0.3;  // else fatigue
  double fatigue_fraction_min = 0.3;
  double fatigue_fraction_max = 0.6;
  double fatigue_ramp_min_s = 0.5;
  double fatigue_ramp_max_s = 2.0;
  double stumble_fraction = 0.1;
  double stumble_min_s = 0.3;
  double stumble_max_s = 0.6;
  double stumble_recovery_s = 1.0;
  std::string validate() const;
};

/// kRecorded is never drawn: it is set (SimParams::event_override) for a recorded patient
/// (docs/simulator.md, "Recorded patients") whose legs give way between the fall's loss of
/// balance (onset_s) and its recorded impact (onset_s + ramp_s).
enum class IncoordinationKind : std::uint8_t {
  kNone = 0,
  kFatigue = 1,
  kStumble = 2,
  kRecorded = 3
};
const char* toString(IncoordinationKind k) noexcept;

/// One drawn event. speedLimit() is the walking speed (m/s) the patient can reach at t.
struct IncoordinationEvent {
  IncoordinationKind kind = IncoordinationKind::kNone;
  double onset_s = std::numeric_limits<double>::infinity();
  double fraction = 1.0;    // achievable fraction of the onset speed at the bottom of the drop
  double ramp_s = 0.0;      // fatigue: time to reach `fraction`; stumble: time at the bottom;
                            // recorded: onset to impact
  double recovery_s = 0.0;  // stumble only

  static IncoordinationEvent draw(const IncoordinationParams& p, util::Rng& rng);
  /// Achievable speed at t for a patient who walked at `onset_speed` when the event began and
  /// can walk at most `max_speed`: max_speed before the onset; fatigue lowers it towards
  /// fraction × onset_speed for good; a stumble drops it to fraction × onset_speed for a moment,
  /// then restores max_speed (so the patient can catch up again); kRecorded ramps linearly
  /// from onset_speed to 0 at the impact (onset_s + ramp_s) and stays at 0.
  double speedLimit(double t_s, double onset_speed, double max_speed) const noexcept;
  bool active(double t_s) const noexcept { return t_s >= onset_s; }
  /// kRecorded: the recorded impact's time; infinity for the other kinds.
  double impactS() const noexcept {
    return kind == IncoordinationKind::kRecorded ? onset_s + ramp_s
                                                 : std::numeric_limits<double>::infinity();
  }
  /// A kRecorded event losing balance at onset_s and hitting the ground at impact_s.
  static IncoordinationEvent recorded(double onset_s, double impact_s) noexcept;
  /// Empty when the event can be simulated, else the problem (for an event set, not drawn).
  std::string validate() const;
  /// Extra forward trunk pitch of a stumble (rad), a smooth bump; 0 for fatigue.
  double stumblePitch(double t_s) const noexcept;
};

}  // namespace walker::sim
