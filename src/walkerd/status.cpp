#include "status.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "walker/hal/drive_link.hpp"
#include "walker/hal/speed_source.hpp"
#include "walker/hal/witmotion_imu.hpp"

namespace walker::daemon {

TimingSummary summarize(const util::LatencyHistogram& h) noexcept {
  TimingSummary t;
  t.count = h.count();
  if (t.count == 0) return t;
  t.max_ns = h.max();
  // mean() is the kept integer sum over the count: their product is that sum again, exactly
  // while it stays below 2^53 ns (104 days of summed lateness).
  t.sum_ns = std::llround(h.mean() * static_cast<double>(t.count));
  try {  // percentile() refuses only a p outside [0, 100], which these are not
    t.p50_ns = h.percentile(50.0);
    t.p99_ns = h.percentile(99.0);
    t.p999_ns = h.percentile(99.9);
  } catch (const std::invalid_argument&) {
  }
  return t;
}

void snapshot(StatusSnapshot& s, const cycle::CycleOutput& out, const app::ControlLoop& loop,
              const util::LatencyHistogram& lateness, const util::LatencyHistogram& compute,
              std::uint64_t records_dropped, std::uint64_t events_dropped) noexcept {
  const telemetry::TelemetryRecord& r = out.record;
  const control::Supervisor& sup = loop.cycle().supervisor();
  s.t_s = r.t_s;
  s.cycles = loop.counters().cycles;
  s.mode = r.mode;
  s.phase = r.phase;
  s.armed = r.armed;
  s.latched = static_cast<std::uint8_t>(out.decision.latched);
  s.last_cause = r.cause;
  s.health = static_cast<std::uint8_t>(sup.health());
  s.fall_probability = static_cast<float>(r.fall_probability);
  s.fall_alarm = r.fall_alarm;
  const predict::FallPredictor* fall = loop.cycle().fallPredictor();
  s.fall_model = fall != nullptr ? 1 : 0;
  s.fall_alarms = fall != nullptr ? fall->counters().alarms : 0;
  const control::RiskTier& risk = loop.cycle().risk();
  s.risk_tier = r.risk_tier;
  s.risk_sources = r.risk_sources;
  s.caution_entries = risk.cautionEntries();
  s.fall_guard_entries_by_source = risk.fallGuardEntriesBySource();
  s.imu_age_s = r.imu_age_s;
  s.speed_age_s = r.speed_age_s;
  s.pose_age_s = r.pose_age_s;
  s.drive_age_s = r.drive_age_s;
  const app::LoopCounters& c = loop.counters();
  s.overruns = c.overruns;
  s.skipped_deadlines = c.skipped_deadlines;
  const app::LoopDevices& d = loop.devices();
  s.imu_samples = d.imu.decoder().samples;
  s.imu_checksum_errors = d.imu.decoder().checksum_errors;
  s.imu_lost = d.imu.decoder().gaps;
  s.imu_disconnects = d.imu.link().disconnects;
  s.imu_resyncs = d.imu.decoder().resyncs;
  s.imu_time_backwards = d.imu.decoder().time_backwards;
  s.pose_implausible = loop.cycle().posesRefused();
  s.drive_disagreement_mps = loop.cycle().driveDisagreementMps();
  s.solver_failures = loop.cycle().solverFailures();
  s.injected_qp_failures = loop.cycle().mpc().injectedFailures();
  s.injected_overruns = c.injected_overruns;
  const hal::UdpSpeedStats& udp = d.speed.stats();
  s.udp_authenticated = d.speed.authenticated() ? 1 : 0;
  s.udp_roles = udp.by_role;
  s.udp_sensor_checksum_errors = udp.sensor_checksum_errors;
  s.udp_channel_errors = udp.channel_errors;
  const hal::WheelBusStats& bus = d.drives.bus().stats();
  s.can_rx = bus.rx_frames;
  s.can_tx = bus.tx_frames;
  s.can_error_frames = bus.error_frames;
  s.can_silent_events = bus.silent_events;
  s.drive_fault_frames = d.drives.stats().faults;
  s.bus_state = static_cast<std::uint8_t>(d.drives.bus().busState());
  s.records_dropped = records_dropped;
  s.events_dropped = events_dropped;
  for (std::size_t i = 0; i < control::kCauseCount; ++i)
    s.transitions[i] = sup.transitionsBy(static_cast<control::Cause>(i));
  s.lateness = summarize(lateness);
  s.compute = summarize(compute);
  for (std::size_t i = 0; i < s.force_command_n.size(); ++i)
    s.force_command_n[i] = r.force_command[static_cast<Eigen::Index>(i)];
  s.force_limit_n = loop.cycle().limits().max_force_n;
  s.drives_enabled = r.enable;
  for (std::size_t i = 0; i < 3; ++i) {
    s.walker_velocity[i] = r.measured_velocity[static_cast<Eigen::Index>(i)];
    s.patient_velocity[i] = r.patient_velocity_measured[static_cast<Eigen::Index>(i)];
  }
  s.speed_updates = c.speed_updates;
  s.pose_updates = c.pose_updates;
  s.drive_feedback = d.drives.stats().feedback;
}

namespace {

nlohmann::ordered_json age(double a) {
  return std::isfinite(a) ? nlohmann::ordered_json(a) : nlohmann::ordered_json();  // null: never
}

nlohmann::ordered_json timing(const TimingSummary& t) {
  return {{"count", t.count},
          {"p50_us", static_cast<double>(t.p50_ns) * 1e-3},
          {"p99_us", static_cast<double>(t.p99_ns) * 1e-3},
          {"p999_us", static_cast<double>(t.p999_ns) * 1e-3},
          {"max_us", static_cast<double>(t.max_ns) * 1e-3}};
}

nlohmann::ordered_json risk(const StatusSnapshot& s) {
  nlohmann::ordered_json sources = nlohmann::ordered_json::array();
  nlohmann::ordered_json entries = nlohmann::ordered_json::object();
  for (std::size_t i = 0; i < std::size(kRiskSourceNames); ++i) {
    if ((s.risk_sources & (1U << i)) != 0) sources.push_back(kRiskSourceNames[i]);
    entries[kRiskSourceNames[i]] = s.fall_guard_entries_by_source[i];
  }
  const std::size_t tier = s.risk_tier < std::size(kRiskTierNames) ? s.risk_tier : 0;
  return {{"tier", kRiskTierNames[tier]},
          {"sources", sources},
          {"caution_entries", s.caution_entries},
          {"fall_guard_entries", entries}};
}

/// A finite number, or null: JSON has no NaN, and a screen must show that one is not a number.
nlohmann::ordered_json number(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json();
}

nlohmann::ordered_json velocity(const std::array<double, 3>& v) {
  return {{"vx_mps", number(v[0])}, {"vy_mps", number(v[1])}, {"vth_rps", number(v[2])}};
}

nlohmann::ordered_json forces(const StatusSnapshot& s) {
  nlohmann::ordered_json command = nlohmann::ordered_json::array();
  for (const double f : s.force_command_n)
    command.push_back(number(f));
  return {{"command_n", command}, {"limit_n", s.force_limit_n}, {"enabled", s.drives_enabled != 0}};
}

/// The ring's entries, oldest first.
nlohmann::ordered_json recentTransitions(const RecentTransitions& r) {
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  const std::uint64_t n = std::min<std::uint64_t>(r.total, RecentTransitions::kCapacity);
  for (std::uint64_t k = r.total - n; k < r.total; ++k) {
    const RecentTransitions::Entry& e = r.entries[k % RecentTransitions::kCapacity];
    list.push_back({{"t_s", e.t_s},
                    {"from", control::toString(static_cast<control::Mode>(e.from))},
                    {"to", control::toString(static_cast<control::Mode>(e.to))},
                    {"cause", control::toString(static_cast<control::Cause>(e.cause))}});
  }
  return list;
}

/// Every reason a datagram can be refused, zeros included: a monitor can count on the keys.
nlohmann::ordered_json rejectedBy(const hal::UdpRoleStats& r) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (std::size_t i = 1; i < protocol::kDatagramErrorCount; ++i)
    j[protocol::toString(static_cast<protocol::DatagramError>(i))] = r.rejected[i];
  j["replayed"] = r.replayed;
  j["out_of_order"] = r.out_of_order;
  j["not_allowed"] = r.not_allowed;
  j["unknown_sender"] = r.unknown_sender;
  j["wrong_role"] = r.wrong_role;
  j["oversize"] = r.oversize;
  return j;
}

nlohmann::ordered_json udpCounts(const hal::UdpRoleStats& r) {
  return {{"received", r.received},        {"accepted", r.accepted},
          {"rejected", r.rejectedTotal()}, {"rejected_by", rejectedBy(r)},
          {"attacks", r.attacks},          {"kernel_dropped", r.kernel_dropped}};
}

/// inputs.udp: the totals (as before issue 22), then by sender role.
nlohmann::ordered_json udpJson(const StatusSnapshot& s) {
  nlohmann::ordered_json roles = nlohmann::ordered_json::object();
  for (std::size_t i = 0; i < hal::kUdpRoleCount; ++i)
    roles[hal::toString(static_cast<hal::UdpRole>(i))] = udpCounts(s.udp_roles[i]);
  nlohmann::ordered_json j = {
      {"authentication", s.udp_authenticated != 0 ? kUdpAuthenticated : kUdpUnauthenticated}};
  j.update(udpCounts(s.udpTotal()));
  j["pose_implausible"] = s.pose_implausible;
  j["sensor_checksum_errors"] = s.udp_sensor_checksum_errors;
  j["channel_errors"] = s.udp_channel_errors;
  j["by_role"] = roles;
  return j;
}

}  // namespace

nlohmann::ordered_json statusJson(const StatusSnapshot& s) {
  using control::Cause;
  nlohmann::ordered_json transitions = nlohmann::ordered_json::object();
  for (std::size_t i = 1; i < control::kCauseCount; ++i)
    if (s.transitions[i] > 0)
      transitions[control::toString(static_cast<Cause>(i))] = s.transitions[i];
  const auto latched = static_cast<Cause>(s.latched);
  return {{"t_s", s.t_s},
          {"mode", control::toString(static_cast<control::Mode>(s.mode))},
          {"phase", control::toString(static_cast<control::StopPhase>(s.phase))},
          {"armed", s.armed != 0},
          {"latched_fault", latched == Cause::kNone ? nlohmann::ordered_json()
                                                    : nlohmann::ordered_json(toString(latched))},
          {"health", control::toString(static_cast<Cause>(s.health))},
          {"last_transition", control::toString(static_cast<Cause>(s.last_cause))},
          {"fall",
           {{"model_loaded", s.fall_model != 0},
            {"probability", s.fall_probability},
            {"alarm", s.fall_alarm != 0},
            {"alarms", s.fall_alarms}}},
          {"risk", risk(s)},
          {"inputs",
           {{"imu",
             {{"age_s", age(s.imu_age_s)},
              {"samples", s.imu_samples},
              {"lost", s.imu_lost},
              {"checksum_errors", s.imu_checksum_errors},
              {"disconnects", s.imu_disconnects},
              {"resyncs", s.imu_resyncs},
              {"time_backwards", s.imu_time_backwards}}},
            {"patient_speed", {{"age_s", age(s.speed_age_s)}, {"updates", s.speed_updates}}},
            {"robot_pose", {{"age_s", age(s.pose_age_s)}, {"updates", s.pose_updates}}},
            {"udp", udpJson(s)},
            {"drives",
             {{"age_s", age(s.drive_age_s)},
              {"bus", hal::toString(static_cast<hal::BusState>(s.bus_state))},
              {"rx_frames", s.can_rx},
              {"tx_frames", s.can_tx},
              {"error_frames", s.can_error_frames},
              {"silent_events", s.can_silent_events},
              {"fault_frames", s.drive_fault_frames},
              {"feedback_frames", s.drive_feedback},
              {"disagreement_mps", number(s.drive_disagreement_mps)}}}}},
          {"loop",
           {{"cycles", s.cycles},
            {"overruns", s.overruns},
            {"skipped_deadlines", s.skipped_deadlines},
            {"records_dropped", s.records_dropped},
            {"events_dropped", s.events_dropped},
            {"lateness", timing(s.lateness)},
            {"lateness_window",
             {{"end_cycle", s.lateness_window_end}, {"timing", timing(s.lateness_window)}}},
            {"compute", timing(s.compute)},
            {"compute_window",
             {{"end_cycle", s.lateness_window_end}, {"timing", timing(s.compute_window)}}},
            {"solver_failures", s.solver_failures}}},
          {"transitions", transitions},
          {"motion",
           {{"walker_velocity", velocity(s.walker_velocity)},
            {"patient_velocity", velocity(s.patient_velocity)}}},
          {"forces", forces(s)},
          {"recent_transitions", recentTransitions(s.recent)},
          {"fault_injection",
           {{"qp_failures", s.injected_qp_failures}, {"overruns", s.injected_overruns}}}};
}

}  // namespace walker::daemon
