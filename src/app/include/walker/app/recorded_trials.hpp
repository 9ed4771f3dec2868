#pragma once
// Recorded patients (docs/simulator.md): real SisFall trials played as the simulated patient's
// chest IMU — the subject's own walking, then one event trial (a fall or a daily activity) —
// with the patient's walking speed following the recording's phases (sim::IncoordinationKind::
// kRecorded). Only the fall model's validation and test subjects may be played: a scenario on
// a training subject would score the model on what it learnt.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "walker/app/sisfall_reader.hpp"
#include "walker/model/types.hpp"
#include "walker/sim/recorded_imu.hpp"
#include "walker/sim/simulated_walker.hpp"

namespace walker::app {

/// Seconds of the subject's walking played before the event trial, unless told otherwise.
inline constexpr double kRecordedWalkS = 20.0;

struct RecordedCase {
  std::string subject;
  std::string activity;  // "F01" … "D19"
  int trial = 0;
  std::string walking_source;  // where the walking prefix was read
  std::string event_source;    // where the event trial was read
  bool fall = false;
  // Simulation seconds (the track starts at sim time 0); onset/impact NaN for activities.
  double event_start_s = 0.0;
  double onset_s = 0.0;
  double impact_s = 0.0;
  std::shared_ptr<const sim::RecordedImuTrack> track;
};

/// How the walker's IMU is mounted and read: the track is converted into that IMU's sensor
/// frame (body_from_sensor: FallConfig::predictorConfig().body_from_sensor) and read at the
/// simulator's IMU rate (sim.sensors.imu.rate_hz).
struct RecordedPlayback {
  Mat3 body_from_sensor = Mat3::Identity();
  double imu_rate_hz = 400.0;
  /// Any SisFall subject, the fall model's training subjects too: for making recordings to
  /// train on ([sim.playback]), never for evaluating the model (the recorded scenario).
  bool any_subject = false;
};

/// The rotation from SisFall's belt-sensor axes into the walker's IMU sensor frame:
/// body_from_sensorᵀ · body_from_sisfall, so that the daemon's mounting transform gives the
/// body-frame vector eval-fall feeds the model (predict::sisfallAxisMap()).
Mat3 sensorFromSisFall(const Mat3& body_from_sensor) noexcept;

/// The fall model's validation (SA04 SA08 SA13 SE02 SE08) and test (SA03 SA09 SA16 SE07)
/// subjects, docs/fall_predictor.md: the only ones a recorded scenario may play.
std::vector<std::string> recordedSubjects();
/// Empty when `subject` may be played; else why not ("SA01: the fall model was trained on it").
std::string recordedSubjectProblem(const std::string& subject);

/// The loss of balance before a fall's impact, as a sample index of the trial (SisFall has no
/// onset label): the end of the last stretch of at least 0.1 s before the impact in which the
/// subject was still carried by the legs — the centred 0.1 s moving averages of |acc| within
/// 1 g ± 0.25 g (no free fall, no hit) and of |ω| below 0.75 rad/s (the trunk not toppling) —
/// clamped to [impact − 1.0 s, impact − 0.5 s] (SisFall's falls take 0.5–1 s from loss of
/// balance to impact). Negative when the impact is less than a second into the trial (the onset
/// then lies in the walking before it).
std::int64_t recordedOnsetIndex(const SisFallTrial& fall);

/// Every trial of `subjects` (empty: all of recordedSubjects()) under `dir` whose activity is in
/// `trials` (codes such as "F01", "D07"; empty: all), as a case: the subject's own walking (D01
/// R01, else its first usable D01 trial, else D02) for walk_s seconds (kRecordedWalkS is the
/// usual choice; looped if shorter, rounded to the 5 ms sample), then the event trial from its
/// first sample. event_start_s = walk_s, impact_s = walk_s + impactIndex() / 200, onset_s from
/// recordedOnsetIndex(). A trial that cannot be used (empty,
/// unreadable, more than 1 % of its lines malformed) is skipped with a note naming it, and
/// counted in `skipped`; so is every trial of a subject without a walking trial. Throws
/// std::invalid_argument for a subject that may not be played (naming it and why), or bad
/// walk_s / trial codes; std::runtime_error when `dir` cannot be listed.
std::vector<RecordedCase> loadRecordedCases(const std::string& dir,
                                            const std::vector<std::string>& subjects,
                                            const std::vector<std::string>& trials, double walk_s,
                                            const SisFallNote& note, int& skipped,
                                            const RecordedPlayback& playback = {});

/// Plays `c` on the simulator: its track as the chest IMU, its event (kRecorded for a fall, at
/// onset_s/impact_s; kNone for an activity) instead of a drawn one, the synthetic incoordination
/// off. The track's rate must be sim.sensors.imu.rate_hz (SimParams::validate says so).
void applyRecorded(const RecordedCase& c, sim::SimParams& sim);

struct WalkerConfig;
/// [sim.playback] (walkerd --sim): loads its one trial (any subject) and applies it to
/// config.sim; nullopt when [sim.playback] is off. Throws std::invalid_argument naming the key
/// when the trial is not there or cannot be used.
std::optional<RecordedCase> applyPlayback(WalkerConfig& config);

}  // namespace walker::app
