// walkerd's status (src/walkerd/status.hpp): what the loop publishes is what it did — the forces
// against their limit, the velocities, the counters the rates come from, the last transitions —
// the JSON keeps every key it had and adds the new ones, and walkerctl monitor's screen finds
// in a real reply every value it shows.
#include "status.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <type_traits>

#include "loop_runner.hpp"
#include "walker/app/monitor_screen.hpp"
#include "walker/app/scenario.hpp"
#include "walker/app/sim_session.hpp"

namespace walker::daemon {
namespace {

static_assert(std::is_trivially_copyable_v<StatusSnapshot>, "the loop publishes it by SeqLock");

const std::string kConfig = std::string(WALKER_SOURCE_DIR) + "/config/walkerd.toml";

struct Rig {
  Rig() : session(app::loadConfig(kConfig), kConfig, idle()) {}
  static app::SimSessionOptions idle() {
    app::SimSessionOptions o;
    o.start = control::Mode::kIdle;
    return o;
  }
  void cycle() {
    const control::OperatorCommand c = runner.before(session.loop());
    session.step(c);
    runner.after(session.output(), session.loop(), true);
    telemetry::TelemetryRecord r;
    while (ch.records.tryPop(r)) {
    }
    app::SessionEvent e;
    while (ch.events.tryPop(e)) {
    }
  }
  void command(control::OperatorCommand c) {
    ch.commands.tryPush({++seq, c});
    cycle();
  }
  StatusSnapshot status() {
    StatusSnapshot s;
    EXPECT_TRUE(ch.status.tryLoad(s));
    return s;
  }
  Channels ch;
  app::SimSession session;
  LoopRunner runner{ch, session.cycle(), 100.0, 0, 5.0};
  std::uint64_t seq = 0;
};

/// Armed and tracking for `cycles` cycles (a multiple of 10: the last one publishes).
std::unique_ptr<Rig> tracking(int cycles) {
  auto r = std::make_unique<Rig>();
  r->command(control::OperatorCommand::kArm);
  r->cycle();  // the inputs come up
  r->command(control::OperatorCommand::kTrack);
  while (r->ch.cycles.load() % 10 != 0 || r->ch.cycles.load() < static_cast<std::uint64_t>(cycles))
    r->cycle();
  return r;
}

TEST(StatusSnapshot, CarriesTheCyclesForcesLimitVelocitiesAndInputCounters) {
  auto r = tracking(300);
  const StatusSnapshot s = r->status();
  const telemetry::TelemetryRecord& rec = r->session.output().record;
  ASSERT_EQ(s.mode, static_cast<std::uint8_t>(control::Mode::kTrack));
  for (int i = 0; i < 4; ++i)
    EXPECT_EQ(s.force_command_n[static_cast<std::size_t>(i)], rec.force_command[i]);
  EXPECT_GT(std::abs(s.force_command_n[0]) + std::abs(s.force_command_n[1]), 0.0);
  EXPECT_EQ(s.force_limit_n, r->session.cycle().limits().max_force_n);
  EXPECT_EQ(s.force_limit_n, 60.0);
  EXPECT_EQ(s.drives_enabled, 1);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(s.walker_velocity[static_cast<std::size_t>(i)], rec.measured_velocity[i]);
    EXPECT_EQ(s.patient_velocity[static_cast<std::size_t>(i)], rec.patient_velocity_measured[i]);
  }
  const app::LoopCounters& c = r->session.loop().counters();
  EXPECT_EQ(s.speed_updates, c.speed_updates);
  EXPECT_EQ(s.pose_updates, c.pose_updates);
  EXPECT_GT(s.speed_updates, 200u);
  EXPECT_EQ(s.drive_feedback, r->session.loop().devices().drives.stats().feedback);
  EXPECT_GT(s.drive_feedback, 200u);
}

TEST(StatusSnapshot, TheLastTransitionsAreKeptWithTimeFromToAndCause) {
  auto r = tracking(100);
  // Track, stop, track, ... : more transitions than the ring holds.
  for (int k = 0; k < 6; ++k) {
    r->command(control::OperatorCommand::kStop);
    for (int i = 0; i < 300 && r->session.output().decision.phase != control::StopPhase::kReleased;
         ++i)
      r->cycle();
    r->command(control::OperatorCommand::kTrack);
    for (int i = 0; i < 10; ++i)
      r->cycle();
  }
  const StatusSnapshot s = r->status();
  const std::uint64_t total =
      s.transitions[static_cast<std::size_t>(control::Cause::kOperatorTrack)] +
      s.transitions[static_cast<std::size_t>(control::Cause::kOperatorStop)];
  EXPECT_EQ(s.recent.total, total);
  ASSERT_GT(s.recent.total, RecentTransitions::kCapacity);
  const nlohmann::ordered_json list = statusJson(s)["recent_transitions"];
  ASSERT_EQ(list.size(), RecentTransitions::kCapacity);
  double t = 0.0;
  for (const auto& e : list) {  // oldest first, alternating
    EXPECT_GT(e["t_s"].get<double>(), t);
    t = e["t_s"].get<double>();
    const bool to_track = e["to"] == "TRACK";
    EXPECT_EQ(e["from"], to_track ? "IDLE" : "TRACK");
    EXPECT_EQ(e["cause"], to_track ? "operator: mode track" : "operator: mode stop");
  }
  EXPECT_EQ(list.back()["to"], "TRACK");
  EXPECT_LE(list.back()["t_s"].get<double>(), s.t_s);
}

TEST(StatusJson, KeepsEveryKeyItHadInItsOrderAndAddsTheNewOnes) {
  auto r = tracking(100);
  const nlohmann::ordered_json j = statusJson(r->status());
  // The keys before issue 20 (scripts read them), in their order; new keys only after them.
  const std::vector<std::pair<std::string, std::vector<std::string>>> before = {
      {"",
       {"t_s", "mode", "phase", "armed", "latched_fault", "health", "last_transition", "fall",
        "risk", "inputs", "loop", "transitions"}},
      {"/fall", {"model_loaded", "probability", "alarm", "alarms"}},
      {"/risk", {"tier", "sources", "caution_entries", "fall_guard_entries"}},
      {"/inputs", {"imu", "patient_speed", "robot_pose", "udp", "drives"}},
      {"/inputs/imu", {"age_s", "samples", "lost", "checksum_errors", "disconnects", "resyncs"}},
      {"/inputs/patient_speed", {"age_s"}},
      {"/inputs/robot_pose", {"age_s"}},
      {"/inputs/udp", {"authentication", "received", "accepted", "rejected", "rejected_by"}},
      {"/inputs/drives",
       {"age_s", "bus", "rx_frames", "tx_frames", "error_frames", "silent_events", "fault_frames"}},
      {"/loop",
       {"cycles", "overruns", "skipped_deadlines", "records_dropped", "events_dropped", "lateness",
        "lateness_window", "compute"}},
  };
  for (const auto& [path, keys] : before) {
    const auto& object = j.at(nlohmann::ordered_json::json_pointer(path));
    std::vector<std::string> have;
    for (const auto& [key, value] : object.items())
      have.push_back(key);
    ASSERT_GE(have.size(), keys.size()) << path;
    EXPECT_EQ(std::vector<std::string>(have.begin(), have.begin() + static_cast<long>(keys.size())),
              keys)
        << path;
  }
  EXPECT_EQ(j["inputs"]["patient_speed"]["updates"], r->status().speed_updates);
  EXPECT_EQ(j["inputs"]["robot_pose"]["updates"], r->status().pose_updates);
  EXPECT_EQ(j["inputs"]["drives"]["feedback_frames"], r->status().drive_feedback);
  EXPECT_EQ(j["forces"]["limit_n"], 60.0);
  EXPECT_EQ(j["forces"]["command_n"].size(), 4u);
  EXPECT_TRUE(j["forces"]["enabled"].get<bool>());
  EXPECT_TRUE(j["motion"]["walker_velocity"]["vy_mps"].is_number());
  EXPECT_TRUE(j["motion"]["patient_velocity"]["vth_rps"].is_number());
  EXPECT_EQ(j["loop"]["compute_window"]["end_cycle"], 0u);  // not 1000 cycles yet
}

TEST(StatusJson, ANonFiniteForceOrVelocityIsNullNeverANumber) {
  StatusSnapshot s;
  s.force_command_n[2] = std::numeric_limits<double>::quiet_NaN();
  s.walker_velocity[0] = std::numeric_limits<double>::infinity();
  const nlohmann::ordered_json j = statusJson(s);
  EXPECT_TRUE(j["forces"]["command_n"][2].is_null());
  EXPECT_TRUE(j["motion"]["walker_velocity"]["vx_mps"].is_null());
  EXPECT_TRUE(j["recent_transitions"].empty());
}

TEST(StatusJson, TheMonitorScreenFindsEveryValueItShowsInARealReply) {
  auto r = tracking(1100);  // past the first window of 1000 cycles
  app::MonitorHistory h;
  nlohmann::ordered_json first = statusJson(r->status());
  first["ok"] = true;
  h.answer(first, "12:00:00");
  for (int i = 0; i < 50; ++i)
    r->cycle();
  h.answer(statusJson(r->status()), "12:00:01");
  app::MonitorFrame f;
  f.socket = "/run/walkerd/control.sock";
  f.clock = "12:00:01";
  const std::vector<std::string> rows = app::renderMonitor(h, f);
  ASSERT_EQ(rows.size(), 24u);
  EXPECT_EQ(rows[0].rfind("walkerd  TRACK  armed  health ok  drives on ", 0), 0u) << rows[0];
  // Every row the daemon fills: no "--" (which stands for a value the reply lacks).
  for (const int i : {0, 1, 3, 4, 6, 7, 9, 10, 13, 14, 15, 16, 18, 19, 20})
    EXPECT_EQ(rows[static_cast<std::size_t>(i)].find("--"), std::string::npos)
        << "row " << i + 1 << ": " << rows[static_cast<std::size_t>(i)];
  EXPECT_NE(rows[13].find("400.0/s"), std::string::npos) << rows[13];  // the IMU's 400 Hz
  EXPECT_NE(rows[18].find("(last 1000 cycles)"), std::string::npos) << rows[18];
  EXPECT_NE(rows[20].find("IDLE → TRACK"), std::string::npos) << rows[20];
  EXPECT_NE(rows[20].find("operator: mode track"), std::string::npos) << rows[20];
}

}  // namespace
}  // namespace walker::daemon
