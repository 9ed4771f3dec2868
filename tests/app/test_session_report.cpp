// The session report (src/app/include/walker/app/session_report.hpp) on recordings built by hand:
// the figures of a known walk, the page's sections and its self-containment, escaping, the
// events table, the force limit's origin, the learning curve, a recording without a session and
// a truncated one.
#include "walker/app/session_report.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>

namespace walker::app {
namespace {

/// A Recording's /walker/cycle part, one cycle at a time; fields not given are 0.
class RecordingBuilder {
 public:
  RecordingBuilder() {
    rec_.cycle_fields = {"t_s",
                         "mode",
                         "phase",
                         "risk_tier",
                         "risk_sources",
                         "fall_alarm",
                         "fall_probability",
                         "cause",
                         "ref_x",
                         "ref_y",
                         "meas_x",
                         "meas_y",
                         "meas_vx",
                         "meas_vy",
                         "patient_meas_vx",
                         "patient_meas_vy",
                         "f1_cmd",
                         "f2_cmd",
                         "f3_cmd",
                         "f4_cmd"};
  }
  void cycle(const std::map<std::string, double>& values) {
    for (const auto& name : rec_.cycle_fields) {
      const auto it = values.find(name);
      rec_.cycle_values.push_back(it == values.end() ? 0.0 : it->second);
    }
    ++rec_.cycles;
  }
  Recording& recording() { return rec_; }

 private:
  Recording rec_;
};

constexpr double kDt = 0.01;  // 100 Hz

/// A straight walk along x at `v` for `seconds`, in TRACK, on the prescription.
Recording straightWalk(double v, double seconds) {
  RecordingBuilder b;
  const int n = static_cast<int>(std::lround(seconds / kDt));
  for (int i = 0; i <= n; ++i) {
    const double t = i * kDt;
    b.cycle({{"t_s", t},
             {"mode", 1},
             {"ref_x", v * t},
             {"meas_x", v * t},
             {"meas_vx", v},
             {"patient_meas_vx", v},
             {"f1_cmd", 10.0},
             {"f2_cmd", -20.0}});
  }
  Recording rec = b.recording();
  rec.file.metadata["walkerd"] = {{"walker_id", "W-7"},
                                  {"patient_id", "P-0042"},
                                  {"started_utc", "2025-03-04T09:30:00Z"},
                                  {"version", "1.23.0"}};
  return rec;
}

bool hasSection(const std::string& html, const std::string& id) {
  return html.find("<section id=\"" + id + "\">") != std::string::npos;
}

TEST(SessionReport, AStraightTenMetreWalkAtHalfAMetrePerSecondHasItsFigures) {
  const SessionFigures f = sessionFigures(straightWalk(0.5, 20.0));
  ASSERT_TRUE(f.has_session);
  EXPECT_NEAR(f.duration_s(), 20.0, 1e-9);
  EXPECT_NEAR(f.moving_s, 20.0, 1e-9);
  EXPECT_NEAR(f.distance_m, 10.0, 1e-6);
  EXPECT_NEAR(f.mean_speed_mps, 0.5, 1e-12);
  EXPECT_NEAR(f.peak_speed_mps, 0.5, 1e-12);
  EXPECT_EQ(f.patient_id, "P-0042");
  EXPECT_EQ(f.walker_id, "W-7");
  EXPECT_TRUE(f.events.empty());
}

TEST(SessionReport, TheDistanceIgnoresTheCamerasJitterWhileStanding) {
  RecordingBuilder b;
  for (int i = 0; i < 6000; ++i)  // a minute standing in TRACK, ±1 mm of noise every cycle
    b.cycle({{"t_s", i * kDt}, {"mode", 1}, {"meas_x", (i % 2 == 0 ? 0.001 : -0.001)}});
  const SessionFigures f = sessionFigures(b.recording());
  ASSERT_TRUE(f.has_session);
  EXPECT_LT(f.distance_m, 0.01);  // the cycle-to-cycle sum would be 12 m
  EXPECT_EQ(f.mean_speed_mps, 0.0);
}

TEST(SessionReport, TheMeanSpeedLeavesOutTheMomentsStandingStill) {
  RecordingBuilder b;
  for (int i = 0; i < 1000; ++i)  // 5 s waiting at the start, then 5 s at 0.8 m/s
    b.cycle({{"t_s", i * kDt}, {"mode", 1}, {"meas_vx", i < 500 ? 0.0 : 0.8}});
  const SessionFigures f = sessionFigures(b.recording());
  EXPECT_NEAR(f.mean_speed_mps, 0.8, 1e-12);
}

TEST(SessionReport, ThePageHasEverySectionAndLoadsNothing) {
  const SessionReport r = sessionReport(straightWalk(0.5, 20.0));
  for (const char* id : {"summary", "path", "speed", "events", "forces", "learning"})
    EXPECT_TRUE(hasSection(r.html, id)) << id;
  EXPECT_TRUE(r.html.starts_with("<!DOCTYPE html>"));
  EXPECT_NE(r.html.find("name=\"viewport\""), std::string::npos);
  for (const char* external : {"src=", "href=", "url(http", "@import", "<script", "<link"})
    EXPECT_EQ(r.html.find(external), std::string::npos) << external;
  EXPECT_NE(r.html.find("10.0 m"), std::string::npos);
  EXPECT_NE(r.html.find("0.50 m/s"), std::string::npos);
  EXPECT_NE(r.html.find("20 s"), std::string::npos);
  EXPECT_NE(r.html.find("<svg"), std::string::npos);
  EXPECT_NE(
      r.html.find("<title>Walking session \u2014 patient P-0042, 2025-03-04 09:30 UTC</title>"),
      std::string::npos);
}

TEST(SessionReport, TextFromTheRecordingIsEscaped) {
  Recording rec = straightWalk(0.5, 2.0);
  rec.file.metadata["walkerd"]["patient_id"] = "<script>alert('x')</script> & \"co\"";
  RecordedEvent mark;
  mark.kind = "mark";
  mark.t_s = mark.at_s = 1.0;
  mark.fields["label"] = "<b>near-fall</b>";
  rec.marks.push_back(mark);
  const std::string html = sessionReport(rec).html;
  EXPECT_EQ(html.find("<script>"), std::string::npos);
  EXPECT_EQ(html.find("<b>near"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; &quot;co&quot;"),
            std::string::npos);
  EXPECT_NE(html.find("&lt;b&gt;near-fall&lt;/b&gt;"), std::string::npos);
}

TEST(SessionReport, ARecordingWithoutCyclesHasNoSession) {
  const SessionReport r = sessionReport(Recording{});
  EXPECT_FALSE(r.figures.has_session);
  EXPECT_NE(r.figures.no_session.find("no /walker/cycle record"), std::string::npos);
  EXPECT_TRUE(r.html.empty());
}

TEST(SessionReport, ARecordingThatNeverLeftIdleHasNoSession) {
  RecordingBuilder b;
  for (int i = 0; i < 100; ++i)
    b.cycle({{"t_s", i * kDt}, {"mode", i < 50 ? 0 : 4}});
  const SessionFigures f = sessionFigures(b.recording());
  EXPECT_FALSE(f.has_session);
  EXPECT_NE(f.no_session.find("never walked"), std::string::npos);
}

/// TRACK from 0 s: CAUTION at 3 s (the lag), FALL_GUARD at 5 s (fall predicted), at 8 s the
/// session ended (IDLE, the tier back to none).
Recording sessionWithAFallGuard() {
  RecordingBuilder b;
  for (int i = 0; i <= 1000; ++i) {
    const double t = i * kDt;
    const bool caution = t >= 3.0 - 1e-9 && t < 5.0 - 1e-9;
    const bool guard = t >= 5.0 - 1e-9 && t < 8.0 - 1e-9;
    b.cycle({{"t_s", t},
             {"mode", guard             ? 2
                      : t >= 8.0 - 1e-9 ? 0
                                        : 1},
             {"risk_tier", guard     ? 2
                           : caution ? 1
                                     : 0},
             {"risk_sources", guard     ? 1
                              : caution ? 2
                                        : 0},
             {"fall_alarm", guard ? 1 : 0},
             {"fall_probability", guard ? 0.9 : 0.1},
             {"cause", guard             ? 7
                       : t >= 8.0 - 1e-9 ? 8
                                         : 0},  // kFallAlarm, kSessionEnded
             {"meas_vx", 0.4}});
  }
  return b.recording();
}

TEST(SessionReport, EveryTierChangeAndFallGuardEntryIsAnEvent) {
  const SessionReport r = sessionReport(sessionWithAFallGuard());
  const auto& events = r.figures.events;
  ASSERT_EQ(events.size(), 3U);
  EXPECT_NEAR(events[0].t_s, 3.0, 1e-9);
  EXPECT_EQ(events[0].what, "tier none \u2192 CAUTION");
  EXPECT_FALSE(events[0].fall_guard_entry);
  EXPECT_EQ(events[0].sources, 2);  // the lag; fall predicted comes later than 3 s + 1 s
  EXPECT_NEAR(events[1].t_s, 5.0, 1e-9);
  EXPECT_TRUE(events[1].fall_guard_entry);
  EXPECT_EQ(events[1].what, "FALL_GUARD entered from TRACK; tier CAUTION \u2192 FALL_GUARD");
  EXPECT_DOUBLE_EQ(events[1].p_fall, 0.9);
  EXPECT_EQ(events[1].sources, 3);  // the lag before it, fall predicted after
  EXPECT_EQ(events[2].what,
            "FALL_GUARD \u2192 IDLE (walker and patient stood still: session ended); tier "
            "FALL_GUARD \u2192 none");
  EXPECT_EQ(fallSourceNames(3), "fall predicted, lag");
  EXPECT_NE(r.html.find("P(fall) around the FALL_GUARD entry at 5.0 s"), std::string::npos);
  EXPECT_NE(r.html.find("fall predicted, lag"), std::string::npos);
}

TEST(SessionReport, AMarkIsListedAtTheMomentItNames) {
  Recording rec = sessionWithAFallGuard();
  RecordedEvent mark;
  mark.kind = "mark";
  mark.t_s = 9.0;
  mark.at_s = 5.5;
  mark.fields["label"] = "near-fall";
  rec.marks.push_back(mark);
  const SessionFigures f = sessionFigures(rec);
  ASSERT_EQ(f.events.size(), 4U);
  EXPECT_NEAR(f.events[2].t_s, 5.5, 1e-9);
  EXPECT_EQ(f.events[2].what, "marked by the therapist: near-fall (marked at 9.0 s)");
  EXPECT_DOUBLE_EQ(f.events[2].p_fall, 0.9);
}

TEST(SessionReport, TheForceLimitComesFromTheRecordedConfiguration) {
  Recording rec = straightWalk(0.5, 2.0);
  rec.file.metadata["config"]["toml"] = "[limits]\nmax_force_n = 60.0\nmax_rate_nps = 600.0\n";
  const SessionReport r = sessionReport(rec);
  EXPECT_TRUE(r.figures.force_limit.from_config);
  EXPECT_DOUBLE_EQ(r.figures.force_limit.newtons, 60.0);
  EXPECT_DOUBLE_EQ(r.figures.peak_wheel_force_n[1], 20.0);
  EXPECT_NE(r.html.find("from the recording's configuration"), std::string::npos);
}

TEST(SessionReport, WithoutAConfiguredLimitTheLargestForceIsDrawnAndSaidSo) {
  Recording rec = straightWalk(0.5, 2.0);
  rec.file.metadata["config"]["toml"] = "this is not [toml";
  const SessionReport r = sessionReport(rec);
  EXPECT_FALSE(r.figures.force_limit.from_config);
  EXPECT_DOUBLE_EQ(r.figures.force_limit.newtons, 20.0);
  EXPECT_NE(r.html.find("names no force limit"), std::string::npos);
}

/// Three ACTIVE repetitions of 5 s, IDLE between them, each learned as it ends; the walker
/// `error_m[k]` beside the prescription in repetition k.
Recording activeSession(const std::vector<double>& error_m) {
  RecordingBuilder b;
  Recording events;
  double t = 0.0;
  for (const double e : error_m) {
    for (int i = 0; i < 500; ++i, t += kDt)
      b.cycle({{"t_s", t}, {"mode", 3}, {"ref_x", t}, {"meas_x", t}, {"meas_y", e}});
    for (int i = 0; i < 100; ++i, t += kDt)
      b.cycle({{"t_s", t}, {"mode", 0}});
    RecordedEvent learned;
    learned.kind = "learned";
    learned.t_s = t - 0.5;
    events.events.push_back(learned);
  }
  Recording rec = b.recording();
  rec.events = events.events;
  return rec;
}

TEST(SessionReport, EachActiveRepetitionHasItsRmsTrackingError) {
  const SessionReport r = sessionReport(activeSession({0.08, 0.05, 0.02}));
  const auto& reps = r.figures.repetitions;
  ASSERT_EQ(reps.size(), 3U);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(reps[k].number, static_cast<int>(k) + 1);
    EXPECT_TRUE(reps[k].learned) << k;
    EXPECT_NEAR(reps[k].t1_s - reps[k].t0_s, 5.0, 1e-6);
  }
  EXPECT_NEAR(reps[0].rms_error_m, 0.08, 1e-12);
  EXPECT_NEAR(reps[2].rms_error_m, 0.02, 1e-12);
  EXPECT_NE(r.html.find("Tracking error per ACTIVE repetition"), std::string::npos);
  EXPECT_NE(r.html.find("0.020 m"), std::string::npos);
}

TEST(SessionReport, ALearnedEventInsideActiveSplitsTheRepetitions) {
  RecordingBuilder b;
  for (int i = 0; i < 1000; ++i)
    b.cycle({{"t_s", i * kDt}, {"mode", 3}});
  Recording rec = b.recording();
  RecordedEvent learned;
  learned.kind = "learned";
  learned.t_s = 5.0;
  rec.events.push_back(learned);
  const auto reps = sessionFigures(rec).repetitions;
  ASSERT_EQ(reps.size(), 2U);
  EXPECT_TRUE(reps[0].learned);
  EXPECT_FALSE(reps[1].learned);  // the recording ended before it was learned
  EXPECT_NEAR(reps[1].t0_s, 5.0, 1e-9);
}

TEST(SessionReport, WithoutActiveTheLearningSectionSaysSoInOneLine) {
  const std::string html = sessionReport(straightWalk(0.5, 2.0)).html;
  EXPECT_NE(html.find("<p>No ACTIVE training in this session.</p>"), std::string::npos);
}

TEST(SessionReport, ATruncatedRecordingGetsAVisibleNote) {
  Recording rec = straightWalk(0.5, 2.0);
  rec.file.problem = McapProblem{McapProblem::Kind::kTruncated, 123456,
                                 "chunk at byte 123456: the file ends inside it"};
  const SessionReport r = sessionReport(rec);
  ASSERT_EQ(r.figures.notes.size(), 1U);
  EXPECT_NE(r.html.find("<p class=\"note\">This recording is cut off"), std::string::npos);
  EXPECT_NE(r.html.find("byte 123456"), std::string::npos);
}

}  // namespace
}  // namespace walker::app
