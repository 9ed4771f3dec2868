#include "walker/app/recorded_trials.hpp"
#include "walker/app/walker_config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <numbers>
#include <stdexcept>

#include "walker/predict/imu_mounting.hpp"

namespace walker::app {

namespace {
// docs/fall_predictor.md, "Split by subject".
const std::vector<std::string> kValidation = {"SA04", "SA08", "SA13", "SE02", "SE08"};
const std::vector<std::string> kTest = {"SA03", "SA09", "SA16", "SE07"};
const std::vector<std::string> kTraining = {"SA01", "SA02", "SA05", "SA06", "SA07", "SA10",
                                            "SA11", "SA12", "SA14", "SA15", "SE01", "SE03",
                                            "SE04", "SE05", "SE09", "SE10"};

constexpr double kAdxl345GPerCount = 32.0 / 8192.0;  // as sisfall_reader.cpp
constexpr double kItg3200RpsPerCount = 4000.0 / 65536.0 * std::numbers::pi / 180.0;
constexpr int kQuietSamples = kSisFallRateHz / 10;  // 0.1 s still carried by the legs
constexpr int kLowPassHalf = kSisFallRateHz / 20;   // ±50 ms: a 0.1 s centred average
constexpr double kBandG = 0.25;    // |acc| within 1 g ± this: neither free fall nor a hit
constexpr double kRateRps = 0.75;  // |ω| below this (43 °/s): the trunk is not toppling
constexpr std::int64_t kMaxFallS = kSisFallRateHz;      // 1.0 s before impact
constexpr std::int64_t kMinFallS = kSisFallRateHz / 2;  // 0.5 s

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

std::string joined(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v)
    out += (out.empty() ? "" : " ") + s;
  return out;
}

bool isActivityCode(const std::string& c) {
  return c.size() == 3 && (c[0] == 'D' || c[0] == 'F') && c[1] >= '0' && c[1] <= '9' &&
         c[2] >= '0' && c[2] <= '9';
}

/// The activity code of a trial file named in a reader's note ("…/F01_SA04_R01.txt: …").
std::string activityOfNote(const std::string& n) {
  const auto txt = n.find(".txt");
  if (txt == std::string::npos || txt < 12) return {};
  return n.substr(txt - 12, 3);
}

/// Why a trial read without error cannot be played, or empty.
std::string unusable(const SisFallTrial& t) {
  if (t.counts.empty()) return "no samples";
  // The reader holds the previous good row for a malformed line: a few keep the timing, many
  // would be played as if recorded.
  if (static_cast<std::size_t>(t.malformed_lines) * 100 > t.counts.size())
    return std::to_string(t.malformed_lines) + " of " + std::to_string(t.counts.size()) +
           " lines malformed (more than 1 %)";
  return {};
}

/// The subject's walking trial: D01 R01, else its first D01, else D02 R01, else its first D02.
const SisFallTrial* walkingTrial(const std::vector<SisFallTrial>& usable) {
  for (const char* act : {"D01", "D02"}) {
    const SisFallTrial* first = nullptr;
    for (const auto& t : usable) {
      if (t.activity != act) continue;
      if (t.trial == 1) return &t;
      if (!first || t.trial < first->trial) first = &t;
    }
    if (first) return first;
  }
  return nullptr;
}
}  // namespace

Mat3 sensorFromSisFall(const Mat3& body_from_sensor) noexcept {
  return body_from_sensor.transpose() *
         predict::bodyFromSensor(predict::sisfallAxisMap(), Vec3::Zero());
}

std::vector<std::string> recordedSubjects() {
  std::vector<std::string> out = kValidation;
  out.insert(out.end(), kTest.begin(), kTest.end());
  return out;
}

std::string recordedSubjectProblem(const std::string& subject) {
  if (contains(kValidation, subject) || contains(kTest, subject)) return {};
  if (contains(kTraining, subject))
    return subject +
           ": the fall model was trained on this subject; a recorded scenario plays "
           "only its validation and test subjects (" +
           joined(recordedSubjects()) + ")";
  return subject + ": not in the fall model's split (validation " + joined(kValidation) +
         ", test " + joined(kTest) + "); a recorded scenario plays only those";
}

std::int64_t recordedOnsetIndex(const SisFallTrial& fall) {
  const auto n = static_cast<std::int64_t>(fall.counts.size());
  const auto impact = static_cast<std::int64_t>(fall.impactIndex());
  // Prefix sums of |acc| (g) and |ω| (rad/s), for the centred moving averages.
  std::vector<double> acc(static_cast<std::size_t>(n) + 1, 0.0);
  std::vector<double> rate(static_cast<std::size_t>(n) + 1, 0.0);
  for (std::int64_t i = 0; i < n; ++i) {
    const auto& c = fall.counts[static_cast<std::size_t>(i)];
    auto norm = [&](int k) {
      return std::sqrt(static_cast<double>(c[k]) * c[k] + static_cast<double>(c[k + 1]) * c[k + 1] +
                       static_cast<double>(c[k + 2]) * c[k + 2]);
    };
    const auto u = static_cast<std::size_t>(i);
    acc[u + 1] = acc[u] + norm(0) * kAdxl345GPerCount;
    rate[u + 1] = rate[u] + norm(3) * kItg3200RpsPerCount;
  }
  auto carried = [&](std::int64_t i) {
    const auto lo = static_cast<std::size_t>(std::max<std::int64_t>(0, i - kLowPassHalf));
    const auto hi = static_cast<std::size_t>(std::min(n - 1, i + kLowPassHalf));
    const auto count = static_cast<double>(hi - lo + 1);
    return std::abs((acc[hi + 1] - acc[lo]) / count - 1.0) <= kBandG &&
           (rate[hi + 1] - rate[lo]) / count < kRateRps;
  };
  // Backwards from the impact: the first carried stretch met is the last one before the fall.
  std::int64_t onset = impact - kMaxFallS;
  int run = 0;
  std::int64_t end = 0;
  for (std::int64_t i = impact - 1; i >= 0; --i) {
    if (!carried(i)) {
      run = 0;
      continue;
    }
    if (run++ == 0) end = i;
    if (run >= kQuietSamples) {
      onset = end + 1;
      break;
    }
  }
  return std::clamp(onset, impact - kMaxFallS, impact - kMinFallS);
}

std::vector<RecordedCase> loadRecordedCases(const std::string& dir,
                                            const std::vector<std::string>& subjects,
                                            const std::vector<std::string>& trials, double walk_s,
                                            const SisFallNote& note, int& skipped,
                                            const RecordedPlayback& playback) {
  if (!(std::isfinite(walk_s) && walk_s >= 0.0 && walk_s <= 3600.0))
    throw std::invalid_argument("walk_s must be in [0, 3600] s, got " + std::to_string(walk_s));
  for (const auto& code : trials)
    if (!isActivityCode(code))
      throw std::invalid_argument("trial \"" + code +
                                  "\" is not a SisFall activity code such as F01 or D07");
  const std::vector<std::string> subs = subjects.empty() ? recordedSubjects() : subjects;
  if (!playback.any_subject)
    for (const auto& s : subs)
      if (auto p = recordedSubjectProblem(s); !p.empty()) throw std::invalid_argument(p);
  auto wanted = [&](const std::string& activity) {
    return trials.empty() || contains(trials, activity);
  };
  auto tell = [&](const std::string& n) {
    if (note) note(n);
  };
  const Mat3 rot = sensorFromSisFall(playback.body_from_sensor);
  const auto walk_n = static_cast<std::size_t>(std::llround(walk_s * kSisFallRateHz));
  const double event_start_s = static_cast<double>(walk_n) / kSisFallRateHz;

  const std::vector<std::string> sources = listSisFallSources(dir, subs);
  for (const auto& s : subs) {
    const bool found = std::any_of(sources.begin(), sources.end(), [&](const std::string& src) {
      const std::string name = src.substr(src.find_last_of('/') + 1);
      return name == s || name == s + ".tar.xz";
    });
    if (!found) tell(std::string(s).append(": no recordings under ").append(dir));
  }
  std::vector<RecordedCase> out;
  for (const auto& source : sources) {
    std::vector<SisFallTrial> usable;
    std::map<std::string, int> first_bad_line;  // trial source → first malformed line
    auto on_note = [&](const std::string& n) {
      tell(n);
      if (const auto p = n.find(": malformed line"); p != std::string::npos) {
        const auto colon = n.rfind(':', p - 1);
        if (colon != std::string::npos)
          first_bad_line.emplace(n.substr(0, colon), std::atoi(n.c_str() + colon + 1));
      } else if ((n.find("skipped, fewer than 2 samples") != std::string::npos ||
                  n.find("cannot read, skipped") != std::string::npos ||
                  n.find("corrupt archive member, skipped") != std::string::npos) &&
                 wanted(activityOfNote(n))) {
        ++skipped;  // the reader's own skip of a trial file, already noted by it
      }
    };
    readSisFallSource(
        source,
        [&](SisFallTrial&& t) {
          if (auto why = unusable(t); !why.empty()) {
            const auto line = first_bad_line.find(t.source);
            if (line != first_bad_line.end())
              why += ", the first at line " + std::to_string(line->second);
            if (wanted(t.activity)) ++skipped;
            tell(t.source + ": skipped, " + why);
            return;
          }
          usable.push_back(std::move(t));
        },
        on_note);
    if (usable.empty()) continue;
    const SisFallTrial* walk = walkingTrial(usable);
    if (!walk) {
      const auto n = std::count_if(usable.begin(), usable.end(),
                                   [&](const SisFallTrial& t) { return wanted(t.activity); });
      skipped += static_cast<int>(n);
      tell(source + ": " + usable.front().subject + " has no usable walking trial (D01 or D02), " +
           std::to_string(n) + " trials skipped");
      continue;
    }
    for (const auto& t : usable) {
      if (!wanted(t.activity)) continue;
      std::vector<msg::ImuSample> samples;
      samples.reserve(walk_n + t.counts.size());
      for (std::size_t i = 0; i < walk_n; ++i)
        samples.push_back(walk->sample(i % walk->counts.size()));  // looped if shorter
      for (std::size_t i = 0; i < t.counts.size(); ++i)
        samples.push_back(t.sample(i));
      RecordedCase c;
      c.subject = t.subject;
      c.activity = t.activity;
      c.trial = t.trial;
      c.walking_source = walk->source;
      c.event_source = t.source;
      c.fall = t.isFall();
      c.event_start_s = event_start_s;
      const double nan = std::numeric_limits<double>::quiet_NaN();
      c.onset_s = c.fall
                      ? event_start_s + static_cast<double>(recordedOnsetIndex(t)) / kSisFallRateHz
                      : nan;
      c.impact_s =
          c.fall ? event_start_s + static_cast<double>(t.impactIndex()) / kSisFallRateHz : nan;
      c.track = std::make_shared<const sim::RecordedImuTrack>(samples, kSisFallRateHz, rot,
                                                              playback.imu_rate_hz);
      out.push_back(std::move(c));
    }
  }
  return out;
}

std::optional<RecordedCase> applyPlayback(WalkerConfig& config) {
  const SimPlaybackConfig& p = config.playback;
  if (p.data.empty()) return std::nullopt;
  RecordedPlayback playback;
  playback.body_from_sensor = config.fall.predictorConfig().body_from_sensor;
  playback.imu_rate_hz = config.sim.sensors.imu.rate_hz;
  playback.any_subject = true;
  std::string notes;
  int skipped = 0;
  std::vector<RecordedCase> cases = loadRecordedCases(
      p.data, {p.subject}, {p.activity}, p.walk_s, [&](const std::string& n) { notes += "; " + n; },
      skipped, playback);
  for (RecordedCase& c : cases)
    if (c.trial == p.trial) {
      applyRecorded(c, config.sim);
      return c;  // a copy: the track is shared, the rest is small
    }
  throw std::invalid_argument("sim.playback: no usable trial " + p.activity + " R" +
                              (p.trial < 10 ? "0" : "") + std::to_string(p.trial) + " of " +
                              p.subject + " under " + p.data + notes);
}

void applyRecorded(const RecordedCase& c, sim::SimParams& sim) {
  sim.recorded_imu = c.track;
  sim.incoordination.enabled = false;
  sim.event_override = c.fall ? sim::IncoordinationEvent::recorded(c.onset_s, c.impact_s)
                              : sim::IncoordinationEvent{};
}

}  // namespace walker::app
