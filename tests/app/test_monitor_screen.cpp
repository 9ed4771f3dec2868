// walkerctl monitor's screen (src/app/include/walker/app/monitor_screen.hpp): fixed status
// replies in, the 24 rows out, byte for byte — Unicode and ASCII, the rates from two answers, a
// daemon that stops answering, missing keys, a terminal smaller than 80 × 24.
#include "walker/app/monitor_screen.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "walker/util/text_columns.hpp"

namespace walker::app {
namespace {

using Json = nlohmann::ordered_json;

/// A reply as walkerd's statusJson() writes it (src/walkerd/status.cpp; the keys the screen
/// reads are checked against the real one in tests/daemon/test_status.cpp), at loop time t_s,
/// with counters that grow with it.
Json reply(double t_s, std::uint64_t cycles, double p_fall) {
  Json s = Json::parse(R"({
    "ok": true,
    "t_s": 0, "mode": "FALL_GUARD", "phase": "none", "armed": true, "latched_fault": null,
    "health": "none", "last_transition": "fall predicted",
    "fall": {"model_loaded": true, "probability": 0, "alarm": true, "alarms": 1},
    "risk": {"tier": "fall_guard", "sources": ["lstm", "lean"], "caution_entries": 3,
             "fall_guard_entries": {"lstm": 1, "displacement": 0, "speed_gap": 0, "lean": 1}},
    "inputs": {
      "imu": {"age_s": 0.0012, "samples": 0, "lost": 2, "checksum_errors": 1, "disconnects": 0,
              "resyncs": 0},
      "patient_speed": {"age_s": 0.0081, "updates": 0},
      "robot_pose": {"age_s": null, "updates": 0},
      "udp": {"authentication": "hmac-sha256", "received": 5001, "accepted": 5000,
              "rejected": 1},
      "drives": {"age_s": 2.5, "bus": "active", "rx_frames": 9, "tx_frames": 9,
                 "error_frames": 0, "silent_events": 0, "fault_frames": 0,
                 "feedback_frames": 0}},
    "loop": {"cycles": 0, "overruns": 1, "skipped_deadlines": 0,
             "lateness_window": {"end_cycle": 12000,
                                 "timing": {"count": 1000, "p99_us": 45.056}},
             "compute_window": {"end_cycle": 12000,
                                "timing": {"count": 1000, "p99_us": 231.424}}},
    "transitions": {"operator: mode track": 2, "operator: mode stop": 1, "fall predicted": 1,
                    "walker and patient stood still: session ended": 1},
    "motion": {"walker_velocity": {"vx_mps": 0.3124, "vy_mps": -0.0211, "vth_rps": 0.0105},
               "patient_velocity": {"vx_mps": 0.4498, "vy_mps": null, "vth_rps": -1.5}},
    "forces": {"command_n": [12.3, -45.0, 0.0, 60.0], "limit_n": 60.0, "enabled": true},
    "recent_transitions": [
      {"t_s": 10.0, "from": "IDLE", "to": "TRACK", "cause": "operator: mode track"},
      {"t_s": 30.0, "from": "TRACK", "to": "IDLE", "cause": "operator: mode stop"},
      {"t_s": 31.5, "from": "IDLE", "to": "TRACK", "cause": "operator: mode track"},
      {"t_s": 60.0, "from": "FALL_GUARD", "to": "IDLE",
       "cause": "walker and patient stood still: session ended"},
      {"t_s": 118.7, "from": "TRACK", "to": "FALL_GUARD", "cause": "fall predicted"}]
  })");
  s["t_s"] = t_s;
  s["loop"]["cycles"] = cycles;
  s["fall"]["probability"] = p_fall;
  s["inputs"]["imu"]["samples"] = cycles * 4;            // 400 per second at 100 Hz
  s["inputs"]["patient_speed"]["updates"] = cycles / 2;  // 50 per second
  s["inputs"]["robot_pose"]["updates"] = cycles / 5;     // 20 per second
  s["inputs"]["drives"]["feedback_frames"] = cycles;
  return s;
}

MonitorFrame frame(Glyphs g = Glyphs::kUnicode) {
  MonitorFrame f;
  f.socket = "/run/walkerd/control.sock";
  f.clock = "14:05:09";
  f.interval_s = 0.5;
  f.glyphs = g;
  return f;
}

/// Polls at 100 Hz cycles, P(fall) rising to `polls` answers.
MonitorHistory answered(int polls) {
  MonitorHistory h;
  for (int i = 0; i < polls; ++i) {
    const auto cycles = static_cast<std::uint64_t>(11900 + 50 * i);
    h.answer(reply(static_cast<double>(cycles) / 100.0, cycles, 0.02 + 0.0225 * i), "14:05:08");
  }
  return h;
}

std::string joined(const std::vector<std::string>& rows) {
  std::string out;
  for (const std::string& r : rows)
    out += r + "\n";
  return out;
}

/// `rows` are `expected` and then empty rows up to the screen's height, byte for byte.
void expectScreen(const std::vector<std::string>& rows, std::vector<std::string> expected,
                  std::size_t width = kMonitorColumns) {
  if (width == kMonitorColumns) expected.resize(kMonitorRows);
  EXPECT_EQ(joined(rows), joined(expected));
  for (const std::string& r : rows) {
    EXPECT_LE(util::displayColumns(r), width) << r;
    EXPECT_EQ(r.find('\n'), std::string::npos);
  }
}

TEST(MonitorScreen, TheFullScreenOfAFallGuardInUnicode) {
  expectScreen(renderMonitor(answered(41), frame()),
               {"walkerd  FALL_GUARD  armed  health ok  drives on                        14:05:09",
                "t 139.0 s  cycle 13900  every 0.5 s  q: quit  socket /run/walkerd/control.sock",
                "",
                "risk      FALL_GUARD  (lstm, lean)              entered: caution 3, fall_guard 2",
                "P(fall)   0.920  ▁▁▁▁▂▂▂▂▂▂▃▃▃▃▃▄▄▄▄▄▄▅▅▅▅▅▆▆▆▆▆▆▇▇▇▇▇███  max 0.920  ALARM",
                "",
                "velocity  walker   vx +0.31  vy -0.02 m/s  vθ +0.01 rad/s  speed 0.31 m/s",
                "          patient  vx +0.45  vy    -- m/s  vθ -1.50 rad/s  speed   -- m/s",
                "",
                "forces N  f1 +12.3 ··········│██········   f2 -45.0 ··████████│··········",
                "±60       f3  +0.0 ··········│··········   f4 +60.0 ··········│██████████",
                "",
                "inputs          age       rate  counters",
                "  imu        1.2 ms    400.0/s  samples 55600, lost 2, checksum errors 1",
                "  speed      8.1 ms     50.0/s  patient (IR); udp accepted 5000, rejected 1",
                "  pose        never     20.0/s  walker (camera)",
                "  drives     2.5 s     100.0/s  bus active, error frames 0, faults 0",
                "",
                "loop      lateness p99 45 us  compute p99 231 us  (last 1000 cycles)  overruns 1",
                "transitions  5 since walkerd started; the last, newest at the bottom:",
                "    109.0 s ago  TRACK → IDLE              operator: mode stop",
                "    107.5 s ago  IDLE → TRACK              operator: mode track",
                "     79.0 s ago  FALL_GUARD → IDLE         walker and patient stood still: sess…",
                "     20.3 s ago  TRACK → FALL_GUARD        fall predicted"});
}

TEST(MonitorScreen, InAsciiOnlyTheRowsWithGlyphsDiffer) {
  const std::vector<std::string> unicode = renderMonitor(answered(41), frame());
  const std::vector<std::string> ascii = renderMonitor(answered(41), frame(Glyphs::kAscii));
  std::vector<std::string> expected = unicode;
  expected[4] = "P(fall)   0.920  ____......:::::------=====++++++*****###  max 0.920  ALARM";
  expected[6] = "velocity  walker   vx +0.31  vy -0.02 m/s  vth +0.01 rad/s  speed 0.31 m/s";
  expected[7] = "          patient  vx +0.45  vy    -- m/s  vth -1.50 rad/s  speed   -- m/s";
  expected[9] = "forces N  f1 +12.3 ..........|##........   f2 -45.0 ..########|..........";
  expected[10] = "+-60      f3  +0.0 ..........|..........   f4 +60.0 ..........|##########";
  expected[20] = "    109.0 s ago  TRACK -> IDLE             operator: mode stop";
  expected[21] = "    107.5 s ago  IDLE -> TRACK             operator: mode track";
  expected[22] = "     79.0 s ago  FALL_GUARD -> IDLE        walker and patient stood still: sess~";
  expected[23] = "     20.3 s ago  TRACK -> FALL_GUARD       fall predicted";
  expectScreen(ascii, expected);
  for (const std::string& r : ascii)
    for (const char c : r)
      EXPECT_LT(static_cast<unsigned char>(c), 0x80U) << r;
}

TEST(MonitorScreen, RatesNeedTwoAnswersOfTheSameRun) {
  MonitorHistory h = answered(1);
  EXPECT_EQ(renderMonitor(h, frame())[13],
            "  imu        1.2 ms         --  samples 47600, lost 2, checksum errors 1");
  // walkerd restarted between two polls: its counters went back, its loop time too.
  h.answer(reply(2.0, 200, 0.01), "14:05:09");
  EXPECT_EQ(renderMonitor(h, frame())[13],
            "  imu        1.2 ms         --  samples 800, lost 2, checksum errors 1");
  h.answer(reply(2.5, 250, 0.01), "14:05:10");
  EXPECT_EQ(renderMonitor(h, frame())[13],
            "  imu        1.2 ms    400.0/s  samples 1000, lost 2, checksum errors 1");
}

TEST(MonitorScreen, AWalkerdThatStopsAnsweringIsSaidSoAndItsOldValuesAreNotShown) {
  MonitorHistory h = answered(3);
  h.noAnswer("walkerd is not running (no control socket at /run/walkerd/control.sock)", "14:05:08");
  h.noAnswer("walkerd is not running (no control socket at /run/walkerd/control.sock)", "14:05:09");
  expectScreen(renderMonitor(h, frame()),
               {"walkerd  NO ANSWER  asking again every 0.5 s                            14:05:09",
                "since 14:05:08, 2 polls unanswered  q: quit  socket /run/walkerd/control.sock", "",
                "walkerd is not running (no control socket at /run/walkerd/control.sock)", "",
                "its last answer, at 14:05:08: FALL_GUARD, t 120.0 s",
                "(the rest of it is not shown: it may no longer be true)"});
  // It answers again: the full screen, the silent polls a gap in P(fall)'s history, no rates
  // across the silence.
  h.answer(reply(200.0, 20000, 0.5), "14:05:10");
  const std::vector<std::string> back = renderMonitor(h, frame());
  EXPECT_EQ(back[4], "P(fall)   0.500  " + std::string(34, ' ') + "▁▁▁  ▅  max 0.500  ALARM");
  EXPECT_EQ(back[13], "  imu        1.2 ms         --  samples 80000, lost 2, checksum errors 1");
}

TEST(MonitorScreen, AWalkerdThatNeverAnswered) {
  MonitorHistory h;
  expectScreen(
      renderMonitor(h, frame()),
      {"walkerd  waiting for its first answer                                   14:05:09"});
  h.noAnswer("no reply from walkerd within 2000 ms on /run/walkerd/control.sock", "14:05:09");
  expectScreen(renderMonitor(h, frame()),
               {"walkerd  NO ANSWER  asking again every 0.5 s                            14:05:09",
                "since 14:05:09, 1 poll unanswered  q: quit  socket /run/walkerd/control.sock", "",
                "no reply from walkerd within 2000 ms on /run/walkerd/control.sock", "",
                "no answer from this walkerd yet"});
}

TEST(MonitorScreen, WhatAReplyLacksShowsAsDashes) {
  // An older walkerd, or the canned server of the CLI tests: no risk, motion, forces, windows.
  MonitorHistory h;
  h.answer(Json::parse(R"({"ok": true, "mode": "IDLE", "armed": false,
                           "loop": {"cycles": 4242, "overruns": 0},
                           "fall": {"probability": 0.02, "alarm": false}})"),
           "14:05:09");
  expectScreen(renderMonitor(h, frame()),
               {"walkerd  IDLE  disarmed  health: --                                     14:05:09",
                "t -- s  cycle 4242  every 0.5 s  q: quit  socket /run/walkerd/control.sock",
                "",
                "risk      --",
                "P(fall)   0.020                                         ▁  max 0.020",
                "",
                "velocity  walker   vx    --  vy    -- m/s  vθ    -- rad/s  speed   -- m/s",
                "          patient  vx    --  vy    -- m/s  vθ    -- rad/s  speed   -- m/s",
                "",
                "forces N  f1    -- ··········│··········   f2    -- ··········│··········",
                "--        f3    -- ··········│··········   f4    -- ··········│··········",
                "",
                "inputs          age       rate  counters",
                "  imu            --         --  samples --, lost --, checksum errors --",
                "  speed          --         --  patient (IR); udp accepted --, rejected --",
                "  pose           --         --  walker (camera)",
                "  drives         --         --  bus --, error frames --, faults --",
                "",
                "loop      lateness p99 --  compute p99 --  overruns 0",
                "transitions  --; the last, newest at the bottom:",
                "  --"});
}

TEST(MonitorScreen, NoFallModelAForceBeyondItsLimitALatchedFaultALongSocketPath) {
  Json s = reply(50.0, 5000, 0.0);
  s["mode"] = "SAFE_STOP";
  s["armed"] = false;
  s["phase"] = "braking";
  s["latched_fault"] = "IMU timeout";
  s["health"] = "IMU timeout";
  s["fall"]["model_loaded"] = false;
  s["forces"]["command_n"] = Json::array({75.0, -61.0, nullptr, -0.04});
  s["risk"]["tier"] = "none";
  s["risk"]["sources"] = Json::array();
  s["recent_transitions"] = Json::array();
  s["transitions"] = Json::object();
  MonitorHistory h;
  h.answer(s, "14:05:09");
  MonitorFrame f = frame();
  f.socket = "/home/someone/a/rather/long/folder/name/for/a/test/rig/build/tests/cli/walkerd.sock";
  expectScreen(renderMonitor(h, f),
               {"walkerd  SAFE_STOP  FAULT: IMU timeout  disarmed  braking  drives on    14:05:09",
                "t 50.0 s  cycle 5000  every 0.5 s  q: quit  socket …build/tests/cli/walkerd.sock",
                "",
                "risk      none                                  entered: caution 3, fall_guard 2",
                "P(fall)   no fall model loaded: the walker will not move",
                "",
                "velocity  walker   vx +0.31  vy -0.02 m/s  vθ +0.01 rad/s  speed 0.31 m/s",
                "          patient  vx +0.45  vy    -- m/s  vθ -1.50 rad/s  speed   -- m/s",
                "",
                "forces N  f1 +75.0 ··········│█████████!   f2 -61.0 !█████████│··········",
                "±60       f3    -- ··········│··········   f4  -0.0 ··········│··········",
                "",
                "inputs          age       rate  counters",
                "  imu        1.2 ms         --  samples 20000, lost 2, checksum errors 1",
                "  speed      8.1 ms         --  patient (IR); udp accepted 5000, rejected 1",
                "  pose        never         --  walker (camera)",
                "  drives     2.5 s          --  bus active, error frames 0, faults 0",
                "",
                "loop      lateness p99 45 us  compute p99 231 us  (last 1000 cycles)  overruns 1",
                "transitions  0 since walkerd started; the last, newest at the bottom:",
                "  none yet"});
}

TEST(MonitorScreen, ASmallerTerminalGetsTheScreenCutAndSaysSo) {
  const std::vector<std::string> full = renderMonitor(answered(2), frame());
  EXPECT_EQ(fitMonitor(full, 80, 24), full);
  EXPECT_EQ(fitMonitor(full, 200, 60), full);
  expectScreen(fitMonitor(full, 60, 10),
               {"walkerd  FALL_GUARD  armed  health ok  drives on            ",
                "t 119.5 s  cycle 11950  every 0.5 s  q: quit  socket /run/wa",
                "terminal 60x10 is smaller than 80x24: the screen is cut",
                "risk      FALL_GUARD  (lstm, lean)              entered: cau",
                "P(fall)   0.042                                        ▁▁  m", "",
                "velocity  walker   vx +0.31  vy -0.02 m/s  vθ +0.01 rad/s  s",
                "          patient  vx +0.45  vy    -- m/s  vθ -1.50 rad/s  s", "",
                "forces N  f1 +12.3 ··········│██········   f2 -45.0 ··██████"},
               60);
  EXPECT_EQ(fitMonitor(full, 79, 24).size(), 24u);
  EXPECT_EQ(fitMonitor(full, 80, 2).size(), 2u);  // no room for the note: only the rows
  EXPECT_TRUE(fitMonitor(full, 0, 24).empty());
}

}  // namespace
}  // namespace walker::app
