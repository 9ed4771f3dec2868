#pragma once
// The graded response (issue 21): how much risk of a fall the walker acts on, in two tiers.
//
//   NONE        the prescription at its own pace (the lag pacing as always).
//   CAUTION     inside TRACK and ACTIVE, never a mode change: the reference eases — its pace
//               scaled toward pacing.caution_pace_scale at a limited rate, the lag pacing
//               tightened (control/paced_reference.hpp) — so that if a fall is coming the
//               walker is already slower and closer to the patient when FALL_GUARD comes, and
//               if not, the patient feels a brief slowing. Raised by any enabled CAUTION source:
//               the fall predictor's CAUTION alarm (a lower probability threshold than
//               FALL_PREDICTED's, from the model file), or the lag, the speed gap or the lean
//               beyond CAUTION's own thresholds. It lasts at least min_dwell_s, then ends by
//               itself once no source holds it (the predictor's alarm has its own hysteresis);
//               the pace comes back within the same rate limit.
//   FALL_GUARD  strong evidence: any source of the fall trigger (control/fall_trigger.hpp:
//               FALL_PREDICTED, the lag, the speed gap, the lean beyond FALL_GUARD's
//               thresholds). The supervisor enters FALL_GUARD on it; the tier stays there while
//               the mode does.
//
// A tier acts only in TRACK and ACTIVE (in ACTIVE the patient leads: the lag and the speed gap
// raise no tier there, as they trigger no FALL_GUARD). A stale or non-finite IMU ends CAUTION at
// once — the predictor's alarm and the lean are then unknown, and the supervisor acts on the
// stale input as it always has (SAFE_STOP in a moving mode). Pure and allocation-free:
// update() once per control cycle; the tier's edges are counted here and tested one by one
// (tests/control/test_risk_tier.cpp; docs/supervisor.md, "Risk tiers").
#include <array>
#include <cstdint>
#include <string>

#include "walker/control/fall_trigger.hpp"

namespace walker::control {

enum class Tier : std::uint8_t { kNone = 0, kCaution = 1, kFallGuard = 2 };
inline constexpr std::size_t kTierCount = 3;
/// "none", "caution", "fall_guard".
const char* toString(Tier t) noexcept;

/// CAUTION's sources (the FallSource bits of fall_trigger.hpp) and how long it lasts at least.
struct CautionParams {
  bool lstm = true;            // the fall predictor's CAUTION alarm
  double lag_m = 0.0;          // the patient's lag beyond this (0: off)
  double speed_gap_mps = 0.0;  // the speed gap beyond this (0: off)
  double lean_rad = 0.0;       // the trunk's tilt beyond this (0: off)
  double min_dwell_s = 1.0;    // once raised, CAUTION lasts at least this long
  /// Empty when usable, else the first problem naming the field.
  std::string validate() const;
};

struct RiskInput {
  double dt_s = 0.01;
  bool acting = false;      // TRACK or ACTIVE: a tier can act
  bool leading = false;     // ACTIVE: the patient leads, the lag and the speed gap are no sign
  bool guard_mode = false;  // the supervisor is in FALL_GUARD
  std::uint8_t guard_sources = 0;  // the fall trigger's sources this cycle (FallSource bits)
  bool caution_alarm = false;      // the fall predictor's CAUTION alarm
  bool imu_fresh = false;          // a fresh, finite IMU sample within its timeout
  double lag_m = 0.0;              // FallTrigger::lag(), speedGap(), lean()
  double speed_gap_mps = 0.0;
  double lean_rad = 0.0;
  bool lean_valid = false;
};

class RiskTier {
 public:
  /// Throws std::invalid_argument naming the field for unusable parameters.
  explicit RiskTier(const CautionParams& params);

  /// One cycle; returns tier().
  Tier update(const RiskInput& in) noexcept;
  /// A session starts (TRACK or ACTIVE entered): NONE, no dwell running. Counters are kept.
  void reset() noexcept;

  Tier tier() const noexcept { return tier_; }
  /// The FallSource bits that hold the tier now: CAUTION's sources at CAUTION, the trigger's at
  /// FALL_GUARD, 0 at NONE.
  std::uint8_t sources() const noexcept { return sources_; }
  /// CAUTION's sources active this cycle, whatever the tier.
  std::uint8_t cautionSources() const noexcept { return caution_sources_; }
  double timeInTier() const noexcept { return in_tier_s_; }

  std::uint64_t cautionEntries() const noexcept { return caution_entries_; }
  std::uint64_t cautionExits() const noexcept { return caution_exits_; }
  std::uint64_t fallGuardEntries() const noexcept { return guard_entries_; }
  /// FALL_GUARD entries each source took part in (index: bit position of FallSource).
  const std::array<std::uint64_t, 4>& fallGuardEntriesBySource() const noexcept {
    return guard_by_source_;
  }
  const CautionParams& params() const noexcept { return p_; }

 private:
  void enter(Tier t) noexcept;

  CautionParams p_;
  Tier tier_ = Tier::kNone;
  std::uint8_t sources_ = 0;
  std::uint8_t caution_sources_ = 0;
  double in_tier_s_ = 0.0;
  std::uint64_t caution_entries_ = 0;
  std::uint64_t caution_exits_ = 0;
  std::uint64_t guard_entries_ = 0;
  std::array<std::uint64_t, 4> guard_by_source_{};
};

}  // namespace walker::control
