// walkerd's Prometheus text (src/walkerd/metrics.hpp): a snapshot renders byte for byte as the
// reviewed file tests/data/metrics/walkerd.prom (which ctest also gives `promtool check
// metrics`), and the conventions hold whatever the values: one series at 1 per state set, an
// input never received infinitely old, the rejection reasons adding up, labels escaped.
#include "metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace walker::daemon {
namespace {

using control::Cause;

const std::string kGolden = std::string(WALKER_SOURCE_DIR) + "/tests/data/metrics/walkerd.prom";

std::size_t at(Cause c) {
  return static_cast<std::size_t>(c);
}

/// A walker in SAFE_STOP after a drive timeout, with a figure of its own in every field.
StatusSnapshot safeStopped() {
  StatusSnapshot s;
  s.t_s = 12.5;
  s.cycles = 1250;
  s.mode = static_cast<std::uint8_t>(control::Mode::kSafeStop);
  s.phase = static_cast<std::uint8_t>(control::StopPhase::kBraking);
  s.armed = 0;
  s.latched = s.last_cause = s.health = static_cast<std::uint8_t>(Cause::kDriveTimeout);
  s.fall_probability = 0.25F;
  s.fall_alarm = 0;
  s.fall_model = 1;
  s.imu_age_s = 0.0025;
  s.speed_age_s = 0.0125;
  s.pose_age_s = 0.004;
  s.drive_age_s = INFINITY;  // the drives never answered
  s.overruns = 3;
  s.skipped_deadlines = 1;
  s.imu_samples = 5000;
  s.imu_checksum_errors = 2;
  s.imu_lost = 1;
  s.imu_resyncs = 2;
  hal::UdpRoleStats& camera = s.udp_roles[static_cast<std::size_t>(hal::UdpRole::kCamera)];
  camera.received = 1300;
  camera.accepted = 1250;
  camera.rejected[static_cast<std::size_t>(protocol::DatagramError::kBadHmac)] = 40;
  camera.rejected[static_cast<std::size_t>(protocol::DatagramError::kBadCrc)] = 3;
  camera.replayed = 5;
  camera.out_of_order = 1;
  camera.oversize = 1;
  camera.attacks = 45;
  s.udp_roles[static_cast<std::size_t>(hal::UdpRole::kUnknown)].unknown_sender = 9;
  s.can_rx = 1249;
  s.can_tx = 1250;
  s.can_silent_events = 1;
  s.bus_state = static_cast<std::uint8_t>(hal::BusState::kSilent);
  s.records_dropped = 7;
  s.fall_alarms = 1;
  s.risk_tier = 1;                         // caution
  s.risk_sources = (1U << 1) | (1U << 3);  // displacement, lean
  s.caution_entries = 4;
  s.fall_guard_entries_by_source = {1, 0, 2, 0};
  s.transitions[at(Cause::kOperatorTrack)] = 3;  // not a SAFE_STOP: not in safe_stops_total
  s.transitions[at(Cause::kImuTimeout)] = 2;
  s.transitions[at(Cause::kDriveTimeout)] = 1;
  s.lateness = {1250, 12288, 50176, 120832, 250000, 20000000};
  s.compute = {1250, 46080, 79872, 155736, 155736, 60000000};
  return s;
}

MetricsContext context() {
  MetricsContext c;
  c.version = "0.1.0";
  c.input_timeout_s = {0.1, 0.2, 0.1, 0.1};
  c.telemetry_written = 1243;
  c.metrics_write_failures = 2;
  return c;
}

/// name{labels} -> value text, for every sample line.
std::map<std::string, std::string> samples(const std::string& text) {
  std::map<std::string, std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    const auto space = line.rfind(' ');
    out[line.substr(0, space)] = line.substr(space + 1);
  }
  return out;
}

/// The label values of `family`'s series whose value is 1.
std::vector<std::string> atOne(const std::string& text, const std::string& family) {
  std::vector<std::string> on;
  for (const auto& [series, value] : samples(text))
    if (series.rfind(family + "{", 0) == 0 && value == "1") {
      const auto q = series.find('"');
      on.push_back(series.substr(q + 1, series.rfind('"') - q - 1));
    }
  return on;
}

TEST(Metrics, RendersTheSnapshotByteForByteAsTheReviewedFile) {
  const std::string got = renderMetrics(safeStopped(), context());
  std::ifstream f(kGolden, std::ios::binary);
  ASSERT_TRUE(f) << kGolden;
  const std::string want((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (got != want) {
    const std::string out = ::testing::TempDir() + "walkerd.prom";
    std::ofstream(out, std::ios::binary) << got;
    FAIL() << "the rendering differs from " << kGolden << "; it is in " << out
           << " (diff them; copy it over only once every changed line is right)";
  }
}

TEST(Metrics, EveryStateSetHasTheCurrentStateAndOnlyItAtOne) {
  const std::string t = renderMetrics(safeStopped(), context());
  EXPECT_EQ(atOne(t, "walkerd_mode"), std::vector<std::string>{"safe_stop"});
  EXPECT_EQ(atOne(t, "walkerd_stop_phase"), std::vector<std::string>{"braking"});
  EXPECT_EQ(atOne(t, "walkerd_fault_latched"), std::vector<std::string>{"drive_timeout"});
  EXPECT_EQ(atOne(t, "walkerd_risk_tier"), std::vector<std::string>{"caution"});
  EXPECT_EQ(atOne(t, "walkerd_can_bus_state"), std::vector<std::string>{"silent"});
  // Every mode is there, whatever the current one is: a query sees all five.
  StatusSnapshot s = safeStopped();
  for (std::size_t m = 0; m < control::kModeCount; ++m) {
    s.mode = static_cast<std::uint8_t>(m);
    const std::string text = renderMetrics(s, context());
    std::string name = control::toString(static_cast<control::Mode>(m));
    for (char& ch : name)
      ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    EXPECT_EQ(atOne(text, "walkerd_mode"), std::vector<std::string>{name});
    std::size_t series = 0;
    for (const auto& [key, value] : samples(text))
      series += key.rfind("walkerd_mode{", 0) == 0 ? 1 : 0;
    EXPECT_EQ(series, control::kModeCount);
  }
}

TEST(Metrics, NothingLatchedLeavesEveryFaultSeriesAtZero) {
  StatusSnapshot s = safeStopped();
  s.mode = static_cast<std::uint8_t>(control::Mode::kTrack);
  s.latched = static_cast<std::uint8_t>(Cause::kNone);
  s.health = static_cast<std::uint8_t>(Cause::kNone);
  const std::string t = renderMetrics(s, context());
  EXPECT_TRUE(atOne(t, "walkerd_fault_latched").empty());
  EXPECT_EQ(samples(t)["walkerd_healthy"], "1");
  // A latched cause outside the table (a corrupt snapshot) is no series at 1 either.
  s.latched = 200;
  EXPECT_TRUE(atOne(renderMetrics(s, context()), "walkerd_fault_latched").empty());
}

TEST(Metrics, AnInputNeverReceivedIsInfinitelyOldAndAnUnknownAgeToo) {
  StatusSnapshot s = safeStopped();
  s.pose_age_s = NAN;
  auto m = samples(renderMetrics(s, context()));
  EXPECT_EQ(m["walkerd_input_age_seconds{input=\"drives\"}"], "+Inf");
  EXPECT_EQ(m["walkerd_input_age_seconds{input=\"robot_pose\"}"], "+Inf");
  EXPECT_EQ(m["walkerd_input_age_seconds{input=\"imu\"}"], "0.0025");
  EXPECT_EQ(m["walkerd_input_timeout_seconds{input=\"patient_speed\"}"], "0.2");
}

TEST(Metrics, TheRejectionReasonsOfEachRoleAddUpToItsRefusals) {
  StatusSnapshot s = safeStopped();
  for (const std::uint64_t wrong_role : {0, 1, 17}) {
    s.udp_roles[static_cast<std::size_t>(hal::UdpRole::kIr)].wrong_role = wrong_role;
    for (std::size_t i = 0; i < hal::kUdpRoleCount; ++i) {
      const std::string role = hal::toString(static_cast<hal::UdpRole>(i));
      const std::string prefix = "walkerd_udp_datagrams_rejected_total{role=\"" + role + "\",";
      std::uint64_t sum = 0;
      for (const auto& [series, value] : samples(renderMetrics(s, context())))
        if (series.rfind(prefix, 0) == 0) sum += std::stoull(value);
      EXPECT_EQ(sum, s.udp_roles[i].rejectedTotal()) << role;
    }
  }
  auto m = samples(renderMetrics(s, context()));
  EXPECT_EQ(m["walkerd_udp_datagrams_rejected_total{role=\"unknown\",reason=\"unknown_sender\"}"],
            "9");
  EXPECT_EQ(m["walkerd_udp_attacks_total{role=\"camera\"}"], "45");
  EXPECT_EQ(m["walkerd_udp_kernel_dropped_total{role=\"camera\"}"], "0");
}

TEST(Metrics, EveryFamilyHasHelpAndTypeBeforeItsSamplesAndCountersEndInTotal) {
  const std::string t = renderMetrics(safeStopped(), context());
  std::map<std::string, std::string> type;
  std::istringstream in(t);
  std::size_t lines = 0;
  std::string help_of;
  for (std::string line; std::getline(in, line); ++lines) {
    if (line.rfind("# HELP ", 0) == 0) {
      help_of = line.substr(7, line.find(' ', 7) - 7);
      continue;
    }
    if (line.rfind("# TYPE ", 0) == 0) {
      const std::string name = line.substr(7, line.find(' ', 7) - 7);
      EXPECT_EQ(name, help_of) << "TYPE without its HELP just before: " << line;
      EXPECT_FALSE(type.count(name)) << "family twice: " << name;
      type[name] = line.substr(line.rfind(' ') + 1);
      if (type[name] == "counter") {
        EXPECT_TRUE(name.ends_with("_total")) << name;
      }
      EXPECT_EQ(name.rfind("walkerd_", 0), 0U) << name;
      continue;
    }
    std::string name = line.substr(0, line.find_first_of("{ "));
    for (const std::string suffix : {"_sum", "_count"})  // a summary's own series
      if (!type.count(name) && name.ends_with(suffix)) {
        name.resize(name.size() - suffix.size());
        const auto family = type.find(name);
        EXPECT_TRUE(family != type.end() && family->second == "summary") << line;
      }
    EXPECT_TRUE(type.count(name)) << "a sample before its family's TYPE: " << line;
  }
  EXPECT_GT(lines, 100U);
  EXPECT_EQ(t.back(), '\n');
  EXPECT_EQ(type["walkerd_mode"], "gauge");
  EXPECT_EQ(type["walkerd_loop_overruns_total"], "counter");
  EXPECT_EQ(type["walkerd_loop_lateness_seconds"], "summary");
}

TEST(Metrics, LabelValuesAreEscapedAsTheTextFormatSays) {
  MetricsContext c = context();
  c.version = "1.0 \"rc\\1\"\nx";
  const std::string t = renderMetrics(safeStopped(), c);
  EXPECT_NE(t.find("walkerd_build_info{version=\"1.0 \\\"rc\\\\1\\\"\\nx\"} 1\n"),
            std::string::npos)
      << t.substr(0, 300);
}

TEST(Metrics, TheLastFileSaysWalkerdIsNoLongerRunning) {
  MetricsContext c = context();
  EXPECT_EQ(samples(renderMetrics(safeStopped(), c))["walkerd_running"], "1");
  c.running = false;
  EXPECT_EQ(samples(renderMetrics(safeStopped(), c))["walkerd_running"], "0");
}

}  // namespace
}  // namespace walker::daemon
