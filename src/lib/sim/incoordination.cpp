#include "walker/sim/incoordination.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

namespace walker::sim {

const char* toString(IncoordinationKind k) noexcept {
  switch (k) {
    case IncoordinationKind::kNone:
      return "none";
    case IncoordinationKind::kFatigue:
      return "fatigue";
    case IncoordinationKind::kStumble:
      return "stumble";
    case IncoordinationKind::kRecorded:
      return "recorded";
  }
  return "unknown";
}

std::string IncoordinationParams::validate() const {
  std::ostringstream s;
  auto range = [&](const char* lo_name, double lo, const char* hi_name, double hi, double min,
                   double max) {
    if (!s.str().empty()) return;
    if (!std::isfinite(lo) || !std::isfinite(hi) || lo < min || hi > max || lo > hi)
      s << lo_name << " and " << hi_name << " must satisfy " << min << " <= " << lo_name
        << " <= " << hi_name << " <= " << max << ", got " << lo << ", " << hi;
  };
  range("earliest_s", earliest_s, "latest_s", latest_s, 0.0, 1e6);
  range("fatigue_fraction_min", fatigue_fraction_min, "fatigue_fraction_max", fatigue_fraction_max,
        0.0, 1.0);
  range("fatigue_ramp_min_s", fatigue_ramp_min_s, "fatigue_ramp_max_s", fatigue_ramp_max_s, 0.01,
        60.0);
  range("stumble_min_s", stumble_min_s, "stumble_max_s", stumble_max_s, 0.01, 10.0);
  range("stumble_probability", stumble_probability, "stumble_probability", stumble_probability, 0.0,
        1.0);
  range("stumble_fraction", stumble_fraction, "stumble_fraction", stumble_fraction, 0.0, 1.0);
  range("stumble_recovery_s", stumble_recovery_s, "stumble_recovery_s", stumble_recovery_s, 0.01,
        60.0);
  return s.str();
}

IncoordinationEvent IncoordinationEvent::draw(const IncoordinationParams& p, util::Rng& rng) {
  IncoordinationEvent e;
  // Always draw the same number of values so that enabling or disabling the event, or changing
  // its kind, does not shift any later random number of the run.
  const double onset = rng.uniform(p.earliest_s, p.latest_s);
  const double kind = rng.uniform();
  const double fraction = rng.uniform(p.fatigue_fraction_min, p.fatigue_fraction_max);
  const double ramp = rng.uniform(p.fatigue_ramp_min_s, p.fatigue_ramp_max_s);
  const double stumble = rng.uniform(p.stumble_min_s, p.stumble_max_s);
  if (!p.enabled) return e;
  e.onset_s = onset;
  if (kind < p.stumble_probability) {
    e.kind = IncoordinationKind::kStumble;
    e.fraction = p.stumble_fraction;
    e.ramp_s = stumble;
    e.recovery_s = p.stumble_recovery_s;
  } else {
    e.kind = IncoordinationKind::kFatigue;
    e.fraction = fraction;
    e.ramp_s = ramp;
  }
  return e;
}

IncoordinationEvent IncoordinationEvent::recorded(double onset_s, double impact_s) noexcept {
  IncoordinationEvent e;
  e.kind = IncoordinationKind::kRecorded;
  e.onset_s = onset_s;
  e.fraction = 0.0;
  e.ramp_s = impact_s - onset_s;
  return e;
}

std::string IncoordinationEvent::validate() const {
  std::ostringstream s;
  if (kind == IncoordinationKind::kNone) return {};
  if (!(std::isfinite(onset_s) && onset_s >= 0.0))
    s << "onset_s must be a finite number >= 0, got " << onset_s;
  else if (!(std::isfinite(ramp_s) && ramp_s > 0.0))
    s << "ramp_s (onset to " << (kind == IncoordinationKind::kRecorded ? "impact" : "bottom")
      << ") must be a finite number > 0, got " << ramp_s;
  else if (!(std::isfinite(fraction) && fraction >= 0.0 && fraction <= 1.0))
    s << "fraction must be in [0, 1], got " << fraction;
  else if (kind == IncoordinationKind::kStumble && !(std::isfinite(recovery_s) && recovery_s > 0.0))
    s << "recovery_s must be a finite number > 0, got " << recovery_s;
  return s.str();
}

namespace {
/// Smooth 0 → 1 over [0, 1] (cosine ease), clamped outside.
double ease(double x) noexcept {
  x = std::clamp(x, 0.0, 1.0);
  return 0.5 - 0.5 * std::cos(std::numbers::pi * x);
}
constexpr double kStumbleDrop_s = 0.1;  // a stumble takes the legs away within ~0.1 s
}  // namespace

double IncoordinationEvent::speedLimit(double t, double onset_speed,
                                       double max_speed) const noexcept {
  if (kind == IncoordinationKind::kNone || t < onset_s) return max_speed;
  const double dt = t - onset_s;
  const double bottom = fraction * onset_speed;
  // Recorded fall: the legs give way steadily from the loss of balance to the impact.
  if (kind == IncoordinationKind::kRecorded)
    return dt >= ramp_s ? 0.0 : onset_speed * (1.0 - dt / ramp_s);
  if (kind == IncoordinationKind::kFatigue)
    return onset_speed - (onset_speed - bottom) * ease(dt / ramp_s);
  // Stumble: fast drop, a plateau at the bottom, then recovery of the full capacity.
  if (dt < kStumbleDrop_s) return onset_speed - (onset_speed - bottom) * ease(dt / kStumbleDrop_s);
  if (dt < kStumbleDrop_s + ramp_s) return bottom;
  return bottom + (max_speed - bottom) * ease((dt - kStumbleDrop_s - ramp_s) / recovery_s);
}

double IncoordinationEvent::stumblePitch(double t) const noexcept {
  if (kind != IncoordinationKind::kStumble || t < onset_s) return 0.0;
  constexpr double kPitch_rad = 0.2;  // ~11°: the trunk pitches forward as the foot catches
  const double total = kStumbleDrop_s + ramp_s + recovery_s;
  const double x = (t - onset_s) / total;
  if (x >= 1.0) return 0.0;
  return kPitch_rad * std::sin(std::numbers::pi * x) * std::sin(std::numbers::pi * x);
}

}  // namespace walker::sim
