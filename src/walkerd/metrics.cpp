#include "metrics.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <iterator>
#include <string_view>

#include "walker/control/mode.hpp"
#include "walker/hal/wheel_bus.hpp"

namespace walker::daemon {

namespace {

using control::Cause;

/// Label values of the causes that stop the walker (Cause::kImuTimeout onwards: SAFE_STOP's).
constexpr const char* kFaultLabels[] = {
    "imu_timeout",     "speed_timeout", "pose_timeout", "drive_timeout", "non_finite",
    "solver_failures", "overruns",      "drive_fault",  "crc_storm",     "drive_disagreement"};
constexpr auto kFirstFault = static_cast<std::size_t>(Cause::kImuTimeout);
static_assert(kFirstFault + std::size(kFaultLabels) == control::kCauseCount,
              "every fault cause has its label value");
constexpr const char* kPhaseLabels[] = {"none", "braking", "releasing", "released"};
constexpr std::size_t kBusStates = static_cast<std::size_t>(hal::BusState::kSilent) + 1;

/// The text of one exposition, family after family.
class Exposition {
 public:
  /// Starts a family: its # HELP and # TYPE lines (`help` holds no backslash and no newline).
  void family(std::string_view name, std::string_view type, std::string_view help) {
    out_.append("# HELP ").append(name).append(" ").append(help).append("\n");
    out_.append("# TYPE ").append(name).append(" ").append(type).append("\n");
  }
  template <class V>
  void sample(std::string_view name, V value) {
    out_.append(name).append(" ");
    number(value);
    out_.append("\n");
  }
  template <class V>
  void sample(std::string_view name, std::string_view label, std::string_view label_value,
              V value) {
    out_.append(name).append("{");
    labelValue(label, label_value);
    out_.append("} ");
    number(value);
    out_.append("\n");
  }
  /// A sample with two labels.
  template <class V>
  void sample(std::string_view name, std::string_view label1, std::string_view value1,
              std::string_view label2, std::string_view value2, V value) {
    out_.append(name).append("{");
    labelValue(label1, value1);
    out_.append(",");
    labelValue(label2, value2);
    out_.append("} ");
    number(value);
    out_.append("\n");
  }
  std::string take() { return std::move(out_); }

 private:
  void labelValue(std::string_view label, std::string_view value) {
    out_.append(label).append("=\"");
    for (const char ch : value) {  // the text format's three escapes
      if (ch == '\\' || ch == '"') out_ += '\\';
      if (ch == '\n') {
        out_.append("\\n");
        continue;
      }
      out_ += ch;
    }
    out_.append("\"");
  }
  void number(std::uint64_t v) {
    char text[24];
    out_.append(text, std::to_chars(std::begin(text), std::end(text), v).ptr);
  }
  void number(double v) {
    if (std::isnan(v)) {
      out_.append("NaN");
    } else if (std::isinf(v)) {
      out_.append(v > 0 ? "+Inf" : "-Inf");
    } else {
      char text[32];  // the shortest text that reads back as the same double
      out_.append(text, std::to_chars(std::begin(text), std::end(text), v).ptr);
    }
  }

  std::string out_;
};

std::uint64_t flag(bool b) {
  return b ? 1 : 0;
}

std::string lower(const char* name) {
  std::string s(name);
  for (char& ch : s)
    ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

/// One gauge series per state, the current one 1 (`label_of(i)` names state i).
template <class LabelOf>
void stateSet(Exposition& e, std::string_view name, std::string_view help, std::string_view label,
              std::size_t states, std::size_t current, LabelOf label_of) {
  e.family(name, "gauge", help);
  for (std::size_t i = 0; i < states; ++i)
    e.sample(name, label, label_of(i), flag(i == current));
}

void counter(Exposition& e, std::string_view name, std::string_view help, std::uint64_t v) {
  e.family(name, "counter", help);
  e.sample(name, v);
}

/// The speed and pose datagrams by sender role (hal::UdpRole) and reason: the reasons of a role
/// add up to its refusals; attacks and the kernel's drops are their own families.
void udpMetrics(Exposition& e, const StatusSnapshot& s) {
  const auto each_role = [&](auto&& f) {
    for (std::size_t i = 0; i < hal::kUdpRoleCount; ++i)
      f(hal::toString(static_cast<hal::UdpRole>(i)), s.udp_roles[i]);
  };
  const auto by_role = [&](const char* name, const char* type, const char* help, auto field) {
    e.family(name, type, help);
    each_role([&](const char* role, const hal::UdpRoleStats& r) {
      e.sample(name, "role", role, field(r));
    });
  };
  by_role("walkerd_udp_datagrams_received_total", "counter",
          "Speed and pose datagrams received, by sender role (camera, ir, unknown).",
          [](const hal::UdpRoleStats& r) { return r.received; });
  by_role("walkerd_udp_datagrams_accepted_total", "counter", "Datagrams that passed every check.",
          [](const hal::UdpRoleStats& r) { return r.accepted; });
  e.family("walkerd_udp_datagrams_rejected_total", "counter",
           "Datagrams refused, by sender role and reason (a role's reasons add up to its "
           "refusals).");
  each_role([&](const char* role, const hal::UdpRoleStats& r) {
    const auto rejected = [&](const char* reason, std::uint64_t n) {
      e.sample("walkerd_udp_datagrams_rejected_total", "role", role, "reason", reason, n);
    };
    for (std::size_t i = 1; i < protocol::kDatagramErrorCount; ++i)
      rejected(protocol::toString(static_cast<protocol::DatagramError>(i)), r.rejected[i]);
    rejected("replayed", r.replayed);
    rejected("out_of_order", r.out_of_order);
    rejected("not_allowed", r.not_allowed);
    rejected("unknown_sender", r.unknown_sender);
    rejected("wrong_role", r.wrong_role);
    rejected("oversize", r.oversize);
  });
  by_role("walkerd_udp_attacks_total", "counter",
          "Refused datagrams that are not a sensor's own (forged, unauthenticated, replayed, "
          "unknown sender): never a fault of the walker.",
          [](const hal::UdpRoleStats& r) { return r.attacks; });
  by_role("walkerd_udp_kernel_dropped_total", "counter",
          "Datagrams the kernel dropped because the socket's receive buffer was full.",
          [](const hal::UdpRoleStats& r) { return r.kernel_dropped; });
  counter(e, "walkerd_udp_sensor_checksum_errors_total",
          "The sensors' own datagrams with a bad CRC (what the checksum storm counts).",
          s.udp_sensor_checksum_errors);
}

void gauge(Exposition& e, std::string_view name, std::string_view help, double v) {
  e.family(name, "gauge", help);
  e.sample(name, v);
}

void supervisor(Exposition& e, const StatusSnapshot& s) {
  stateSet(e, "walkerd_mode", "The supervisor's mode (docs/supervisor.md): 1 for the current one.",
           "mode", control::kModeCount, s.mode,
           [](std::size_t i) { return lower(control::toString(static_cast<control::Mode>(i))); });
  stateSet(e, "walkerd_stop_phase",
           "Where a controlled stop is (none: a moving mode drives the wheels): 1 for the current "
           "phase.",
           "phase", std::size(kPhaseLabels), s.phase,
           [](std::size_t i) { return kPhaseLabels[i]; });
  e.family("walkerd_armed", "gauge", "1 while the operator has armed the walker.");
  e.sample("walkerd_armed", flag(s.armed != 0));
  const std::size_t latched =  // past the last label while nothing is latched: every series 0
      s.latched >= kFirstFault ? s.latched - kFirstFault : std::size(kFaultLabels);
  stateSet(e, "walkerd_fault_latched",
           "The fault that holds the walker in SAFE_STOP until walkerctl reset-fault: 1 for it, "
           "all 0 when none is latched.",
           "cause", std::size(kFaultLabels), latched,
           [](std::size_t i) { return kFaultLabels[i]; });
  e.family("walkerd_healthy", "gauge",
           "1 while the supervisor sees no fault in the inputs (TRACK and ACTIVE are refused "
           "otherwise).");
  e.sample("walkerd_healthy", flag(s.health == 0));
  e.family("walkerd_safe_stops_total", "counter", "Entries into SAFE_STOP, by the fault's cause.");
  for (std::size_t i = 0; i < std::size(kFaultLabels); ++i)
    e.sample("walkerd_safe_stops_total", "cause", kFaultLabels[i], s.transitions[kFirstFault + i]);
}

void risk(Exposition& e, const StatusSnapshot& s) {
  stateSet(e, "walkerd_risk_tier",
           "The fall-risk tier (none, caution, fall_guard): 1 for the current one.", "tier",
           std::size(kRiskTierNames), s.risk_tier, [](std::size_t i) { return kRiskTierNames[i]; });
  e.family("walkerd_risk_source", "gauge", "1 for each source that holds the risk tier now.");
  for (std::size_t i = 0; i < std::size(kRiskSourceNames); ++i)
    e.sample("walkerd_risk_source", "source", kRiskSourceNames[i],
             flag((s.risk_sources & (1U << i)) != 0));
  counter(e, "walkerd_caution_entries_total", "Entries into the CAUTION tier.", s.caution_entries);
  e.family("walkerd_fall_guard_entries_total", "counter",
           "Entries into FALL_GUARD, by the source that triggered it.");
  for (std::size_t i = 0; i < std::size(kRiskSourceNames); ++i)
    e.sample("walkerd_fall_guard_entries_total", "source", kRiskSourceNames[i],
             s.fall_guard_entries_by_source[i]);
  gauge(e, "walkerd_fall_model_loaded",
        "1 when the fall model is loaded (the walker never moves without it).",
        static_cast<double>(s.fall_model != 0));
  gauge(e, "walkerd_fall_probability", "The fall predictor's last output (0 to 1).",
        static_cast<double>(s.fall_probability));
  gauge(e, "walkerd_fall_alarm", "1 while the fall predictor's alarm is raised.",
        static_cast<double>(s.fall_alarm != 0));
  counter(e, "walkerd_fall_alarms_total", "Fall alarms the predictor raised.", s.fall_alarms);
}

void inputs(Exposition& e, const StatusSnapshot& s, const MetricsContext& c) {
  const double ages[] = {s.imu_age_s, s.speed_age_s, s.pose_age_s, s.drive_age_s};
  static_assert(std::size(ages) == std::size(kMetricsInputs));
  e.family("walkerd_input_age_seconds", "gauge",
           "Time since the input's last sample; +Inf: none received yet.");
  for (std::size_t i = 0; i < std::size(ages); ++i)
    e.sample("walkerd_input_age_seconds", "input", kMetricsInputs[i],
             std::isnan(ages[i]) ? INFINITY : ages[i]);
  e.family("walkerd_input_timeout_seconds", "gauge",
           "The supervisor's timeout of the input: older is a fault.");
  for (std::size_t i = 0; i < std::size(ages); ++i)
    e.sample("walkerd_input_timeout_seconds", "input", kMetricsInputs[i], c.input_timeout_s[i]);

  counter(e, "walkerd_imu_samples_total", "IMU samples decoded.", s.imu_samples);
  counter(e, "walkerd_imu_samples_lost_total",
          "IMU samples missing, counted from the IMU's own time packets.", s.imu_lost);
  counter(e, "walkerd_imu_checksum_errors_total", "IMU packets with a bad checksum.",
          s.imu_checksum_errors);
  counter(e, "walkerd_imu_disconnects_total", "Times the IMU's serial device went away.",
          s.imu_disconnects);
  counter(e, "walkerd_imu_resyncs_total", "Times the IMU decoder searched for the next packet.",
          s.imu_resyncs);
  counter(e, "walkerd_imu_time_backwards_total",
          "IMU time packets earlier than the one before (the sensor's clock set back).",
          s.imu_time_backwards);
  counter(e, "walkerd_pose_implausible_total",
          "Camera poses refused: farther from the last one than the walker can move.",
          s.pose_implausible);

  gauge(e, "walkerd_udp_authenticated",
        "1 when the speed and pose datagrams must carry a valid HMAC; 0: anyone who reaches the "
        "port can move the walker.",
        static_cast<double>(s.udp_authenticated != 0));
  udpMetrics(e, s);

  stateSet(e, "walkerd_can_bus_state", "The wheel bus' state: 1 for the current one.", "state",
           kBusStates, s.bus_state,
           [](std::size_t i) { return hal::toString(static_cast<hal::BusState>(i)); });
  counter(e, "walkerd_can_frames_received_total", "CAN frames received on the wheel bus.",
          s.can_rx);
  counter(e, "walkerd_can_frames_sent_total", "CAN frames sent on the wheel bus.", s.can_tx);
  counter(e, "walkerd_can_error_frames_total", "CAN error frames.", s.can_error_frames);
  counter(e, "walkerd_can_silent_events_total",
          "Times the wheel bus fell silent (no frame for the silence timeout).",
          s.can_silent_events);
  counter(e, "walkerd_drive_fault_frames_total", "Fault frames the drives sent.",
          s.drive_fault_frames);
}

void summary(Exposition& e, std::string_view name, std::string_view help, const TimingSummary& t) {
  e.family(name, "summary", help);
  const std::string n(name);
  // A division, not a product with 1e-9: the quotient is correctly rounded, so 46080 ns prints
  // as 4.608e-05 and not as 4.6080000000000006e-05.
  const auto s = [](std::int64_t ns) { return static_cast<double>(ns) / 1e9; };
  e.sample(n, "quantile", "0.5", s(t.p50_ns));
  e.sample(n, "quantile", "0.99", s(t.p99_ns));
  e.sample(n, "quantile", "0.999", s(t.p999_ns));
  e.sample(n, "quantile", "1", s(t.max_ns));
  e.sample(n + "_sum", s(t.sum_ns));
  e.sample(n + "_count", t.count);
}

void loop(Exposition& e, const StatusSnapshot& s) {
  counter(e, "walkerd_loop_cycles_total", "Control cycles run.", s.cycles);
  counter(e, "walkerd_loop_overruns_total", "Cycles that ended after their deadline.", s.overruns);
  counter(e, "walkerd_loop_skipped_deadlines_total",
          "Deadlines skipped to catch up after an overrun.", s.skipped_deadlines);
  summary(e, "walkerd_loop_lateness_seconds",
          "How late the loop woke for its cycle, over every cycle since walkerd started.",
          s.lateness);
  summary(e, "walkerd_loop_compute_seconds",
          "How long a cycle computed, over every cycle since walkerd started.", s.compute);
}

void daemon(Exposition& e, const StatusSnapshot& s, const MetricsContext& c) {
  e.family("walkerd_telemetry_records_lost_total", "counter",
           "Telemetry records lost: the loop's queue to the writer was full, or the file could "
           "not take them.");
  e.sample("walkerd_telemetry_records_lost_total", "reason", "queue_full", s.records_dropped);
  e.sample("walkerd_telemetry_records_lost_total", "reason", "write_failed", c.telemetry_lost);
  counter(e, "walkerd_telemetry_records_written_total",
          "Telemetry records written to the file by the daemon.", c.telemetry_written);
  counter(e, "walkerd_events_dropped_total",
          "Loop events (transitions, refusals) not logged: their queue was full.",
          s.events_dropped);
  counter(e, "walkerd_metrics_write_failures_total",
          "Times this file could not be written (it shows those before the last success).",
          c.metrics_write_failures);
}

}  // namespace

std::string renderMetrics(const StatusSnapshot& s, const MetricsContext& c) {
  Exposition e;
  e.family("walkerd_build_info", "gauge",
           "Always 1, labelled with the version of walkerd that writes this file.");
  e.sample("walkerd_build_info", "version", c.version, std::uint64_t{1});
  gauge(e, "walkerd_running",
        "1 while walkerd runs; 0 in the last file, written as it exits cleanly.",
        static_cast<double>(c.running));
  supervisor(e, s);
  risk(e, s);
  inputs(e, s, c);
  loop(e, s);
  daemon(e, s, c);
  return e.take();
}

}  // namespace walker::daemon
