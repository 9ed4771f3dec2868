// The configuration table, part 5: the daemon's supervisor (SPEC §8), how the reference joins
// the path and how the walker stops, and the process set-up (SPEC §10).
#include "config_table_builder.hpp"

namespace walker::app::table {

namespace {

void supervisorKeys(Builder& b) {
  using S = SupervisorConfig;
  b.section("supervisor",
            kRule +
                "\nThe daemon (SPEC §8, §10). The supervisor: every input has an age and a "
                "timeout; a timeout, a fault streak or a storm of bad frames stops the walker "
                "(SAFE_STOP).");
  auto s = b.keysOf([](auto& c) -> auto& { return c.supervisor; });
  s.key("imu_timeout_s", &S::imu_timeout_s)
      .leftOpen(0.0, 10.0)
      .unit("s")
      .reloadable()
      .doc("chest IMU");
  s.key("speed_timeout_s", &S::speed_timeout_s)
      .leftOpen(0.0, 10.0)
      .unit("s")
      .reloadable()
      .doc("IR patient speed");
  s.key("pose_timeout_s", &S::pose_timeout_s)
      .leftOpen(0.0, 10.0)
      .unit("s")
      .reloadable()
      .doc("camera pose");
  s.key("drive_timeout_s", &S::drive_timeout_s)
      .leftOpen(0.0, 10.0)
      .unit("s")
      .reloadable()
      .doc("drive feedback");
  s.key("solver_failure_streak", &S::solver_failure_streak)
      .closed(1, 1000)
      .reloadable()
      .doc("consecutive QP failures");
  s.key("crc_storm_errors", &S::crc_storm_errors)
      .closed(1, 1000000)
      .reloadable()
      .doc("checksum/CRC/error frames within crc_storm_window_s");
  s.key("crc_storm_window_s", &S::crc_storm_window_s).leftOpen(0.0, 60.0).unit("s").reloadable();
  s.key("fall_guard", &S::fall_guard)
      .doc("enter FALL_GUARD on the fall alarm (false: alarms are only counted)");
  s.key("auto_arm", &S::auto_arm)
      .doc("--sim only: arm and enter start_mode at start (refused on real devices)");
  s.key("start_mode", &S::start_mode).oneOf({"idle", "track", "active"}).doc("with auto_arm");
  s.key("at_rest_speed_mps", &S::at_rest_speed_mps)
      .leftOpen(0.0, 1.0)
      .unit("m/s")
      .doc("standing still below this");
  s.key("at_rest_rate_rps", &S::at_rest_rate_rps).leftOpen(0.0, 1.0).unit("rad/s");
  s.key("fall_guard_stop_hold_s", &S::fall_guard_stop_hold_s)
      .leftOpen(0.0, 60.0)
      .unit("s")
      .doc("FALL_GUARD ends (gentle stop, IDLE) once walker and patient stood this long");
  s.key("fall_guard_reference", &S::fall_guard_reference)
      .oneOf({"psr", "persistence", "blend", "decel"})
      .doc(
          "what FALL_GUARD follows: PSR's prediction, the measured velocity held, their mean, "
          "or the measured velocity decelerating at fall_guard_decel_mps2");
  s.key("fall_guard_decel_mps2", &S::fall_guard_decel_mps2)
      .leftOpen(0.0, 10.0)
      .unit("m/s^2")
      .doc(
          "the gentle stop: FALL_GUARD never goes faster than the speed at entry falling at "
          "this rate (and decel's deceleration)");
}

void plausibilityKeys(Builder& b) {
  using P = PlausibilityConfig;
  b.section("plausibility",
            "Inputs the walker cannot produce (docs/supervisor.md, \"Implausible inputs\"). A "
            "camera pose farther from the last accepted one than pose_max_speed_mps * dt + "
            "pose_margin_m (or turned more than pose_max_rate_rps * dt + pose_margin_rad) is "
            "refused and counted; one that persists ends in the pose timeout. Drive feedback "
            "that disagrees with the camera's velocity for too long is a fault.");
  auto p = b.keysOf([](auto& c) -> auto& { return c.plausibility; });
  p.key("pose_max_speed_mps", &P::pose_max_speed_mps)
      .leftOpen(0.0, 10.0)
      .unit("m/s")
      .doc("the fastest the walker can move (>= mpc.max_velocity; default: it plus max_slack)");
  p.key("pose_max_rate_rps", &P::pose_max_rate_rps)
      .leftOpen(0.0, 10.0)
      .unit("rad/s")
      .doc("the fastest it can turn (>= mpc.max_velocity's rate)");
  p.key("pose_margin_m", &P::pose_margin_m)
      .closed(0.0, 1.0)
      .unit("m")
      .doc("the camera's noise and the receipt times' jitter");
  p.key("pose_margin_rad", &P::pose_margin_rad).closed(0.0, 1.0).unit("rad");
  p.key("drive_tolerance_mps", &P::drive_tolerance_mps)
      .leftOpen(0.0, 5.0)
      .unit("m/s")
      .doc("largest |reported - implied| rim speed of any wheel that is agreement");
  p.key("drive_disagreement_s", &P::drive_disagreement_s)
      .leftOpen(0.0, 10.0)
      .unit("s")
      .doc("a disagreement lasting longer stops the walker (SAFE_STOP)");
}

void fallPreventionKeys(Builder& b) {
  using T = TriggerConfig;
  b.section("trigger",
            "What enters FALL_GUARD (docs/fall_prevention.md): the fall predictor's alarm and "
            "what else the walker sees of a coming fall. Any enabled source triggers; a "
            "threshold of 0 disables its source.");
  auto t = b.keysOf([](auto& c) -> auto& { return c.trigger; });
  t.key("lstm", &T::lstm).doc("the fall predictor's FALL_PREDICTED");
  t.key("displacement_m", &T::displacement_m)
      .closed(0.0, 2.0)
      .unit("m")
      .doc(
          "the patient's estimated distance from the support point (IR speed - walker speed, "
          "integrated)");
  t.key("speed_gap_mps", &T::speed_gap_mps)
      .closed(0.0, 5.0)
      .unit("m/s")
      .doc(
          "the patient falling behind the support point along the walker's motion, "
          "low-passed over speed_gap_filter_s");
  t.key("lean_rad", &T::lean_rad)
      .closed(0.0, 1.6)
      .unit("rad")
      .doc(
          "the trunk's tilt from vertical (the fall predictor's tilt channel), low-passed over "
          "lean_filter_s");
  t.key("displacement_leak_s", &T::displacement_leak_s)
      .closed(0.0, 100000.0)
      .unit("s")
      .doc("the displacement estimate forgets a sensor bias over this time (0: never)");
  t.key("speed_gap_filter_s", &T::speed_gap_filter_s).leftOpen(0.0, 10.0).unit("s");
  t.key("lean_filter_s", &T::lean_filter_s).leftOpen(0.0, 10.0).unit("s");
  t.key("support_point_m", &T::support_point_body)
      .unit("m")
      .doc("where the patient stands, walker frame");

  using C = CautionConfig;
  b.section("caution",
            "The graded response's first tier (docs/supervisor.md, \"Risk tiers\"): inside TRACK "
            "and ACTIVE the reference eases (see [pacing]) while any enabled source holds; a "
            "threshold of 0 disables its source. FALL_GUARD's sources are [trigger].");
  auto k = b.keysOf([](auto& c) -> auto& { return c.caution; });
  k.key("lstm", &C::lstm).doc("the fall predictor's CAUTION alarm (fall.caution_threshold)");
  k.key("lag_m", &C::lag_m)
      .closed(0.0, 2.0)
      .unit("m")
      .doc("the patient's lag behind the support point beyond this");
  k.key("speed_gap_mps", &C::speed_gap_mps)
      .closed(0.0, 5.0)
      .unit("m/s")
      .doc("the patient falling behind the support point faster than this");
  k.key("lean_rad", &C::lean_rad)
      .closed(0.0, 1.6)
      .unit("rad")
      .doc("the trunk's tilt from vertical (the fall predictor's tilt channel) beyond this");
  k.key("min_dwell_s", &C::min_dwell_s)
      .closed(0.0, 60.0)
      .unit("s")
      .doc("once raised, CAUTION lasts at least this long");

  using P = PacingConfig;
  b.section("pacing",
            "TRACK and ACTIVE never drive away from a patient who lags: the prescription's clock "
            "slows from wait_start_m of lag and stands still at wait_full_m.");
  auto p = b.keysOf([](auto& c) -> auto& { return c.pacing; });
  p.key("enabled", &P::enabled).doc("false: the prescription's own timing, whatever the patient");
  p.key("wait_start_m", &P::wait_start_m).closed(0.0, 2.0).unit("m");
  p.key("wait_full_m", &P::wait_full_m).leftOpen(0.0, 2.0).unit("m");
  p.key("max_rate_change_per_s", &P::max_rate_change_per_s)
      .leftOpen(0.0, 100.0)
      .unit("1/s")
      .doc("how fast the prescription's pace may change");
  p.key("caution_pace_scale", &P::caution_pace_scale)
      .leftOpen(0.0, 1.0)
      .doc("CAUTION: the prescription's pace at most this fraction");
  p.key("caution_rate_change_per_s", &P::caution_rate_change_per_s)
      .leftOpen(0.0, 100.0)
      .unit("1/s")
      .doc("CAUTION: how fast the pace eases, and comes back after it");
  p.key("caution_lag_scale", &P::caution_lag_scale)
      .leftOpen(0.0, 1.0)
      .doc("CAUTION: wait_start_m and wait_full_m scaled by this (the walker waits sooner)");
}

void motionKeys(Builder& b) {
  using J = JoinConfig;
  b.section("join",
            "Entering TRACK or ACTIVE: the reference joins the path from the walker's own state "
            "within these limits.");
  auto j = b.keysOf([](auto& c) -> auto& { return c.join; });
  j.key("enabled", &J::enabled).doc("false: the paper's step start");
  j.key("max_speed_mps", &J::max_speed_mps).leftOpen(0.0, 5.0).unit("m/s");
  j.key("max_accel_mps2", &J::max_accel_mps2).leftOpen(0.0, 10.0).unit("m/s^2");
  j.key("max_jerk_mps3", &J::max_jerk_mps3).leftOpen(0.0, 100.0).unit("m/s^3");
  j.key("max_rate_rps", &J::max_rate_rps).leftOpen(0.0, 5.0).unit("rad/s");
  j.key("max_angular_accel_rps2", &J::max_angular_accel_rps2).leftOpen(0.0, 10.0).unit("rad/s^2");
  j.key("max_angular_jerk_rps3", &J::max_angular_jerk_rps3).leftOpen(0.0, 100.0).unit("rad/s^3");

  using S = StopConfig;
  b.section("stop", "Controlled stops (SAFE_STOP, stop/disarm, SIGTERM).");
  auto s = b.keysOf([](auto& c) -> auto& { return c.stop; });
  s.key("decel_mps2", &S::decel_mps2).leftOpen(0.0, 10.0).unit("m/s^2");
  s.key("angular_decel_rps2", &S::angular_decel_rps2).leftOpen(0.0, 10.0).unit("rad/s^2");
  s.key("timeout_s", &S::timeout_s)
      .leftOpen(0.0, 60.0)
      .unit("s")
      .doc("braking lasts at most this long, then the forces ramp to zero");
}

void processKeys(Builder& b) {
  using D = DaemonConfig;
  b.section("daemon");
  auto d = b.keysOf([](auto& c) -> auto& { return c.daemon; });
  d.key("telemetry_file", &D::telemetry_file).path().doc("per-cycle telemetry (\"\" = none)");
  d.key("flight_recorder", &D::flight_recorder)
      .path()
      .doc(
          "the last flight_recorder_s of records, written by the loop into a shared mapping of "
          "this file, which survives a crash of walkerd: on tmpfs (the unit's "
          "RuntimeDirectory; walkerctl telemetry FILE reads it; \"\" = none)");
  d.key("flight_recorder_copy", &D::flight_recorder_copy)
      .path()
      .doc(
          "the flight recorder copied to this disk file every second, for a power cut (\"\" = "
          "none; the unit's StateDirectory)");
  d.key("flight_recorder_s", &D::flight_recorder_s)
      .closed(1.0, 600.0)
      .unit("s")
      .doc("how much the flight recorder keeps");
  d.key("control_socket", &D::control_socket)
      .path()
      .nonEmpty()
      .doc("Unix socket for walkerctl (0660)");
  d.key("control_group", &D::control_group)
      .nonEmpty()
      .doc("this group (and root) may send moving commands");
  d.key("lock_dir", &D::lock_dir)
      .path()
      .nonEmpty()
      .doc(
          "instance locks of the devices; created if missing (walkerd's own: "
          "the unit's RuntimeDirectory)");
  d.key("log_level", &D::log_level).oneOf({"trace", "debug", "info", "warn", "error"}).reloadable();
  d.key("fault_injection", &D::fault_injection)
      .doc(
          "accept `walkerctl inject qp-failure|overrun N` (testing only: an injected fault "
          "stops the walker; docs/daemon.md, \"Fault injection\")");

  using R = RealtimeConfig;
  b.section("daemon.realtime", {}, "when permitted; else a warning and normal scheduling");
  auto r = b.keysOf([](auto& c) -> auto& { return c.daemon.realtime; });
  r.key("lock_memory", &R::lock_memory).doc("mlockall");
  r.key("prefault_stack_kib", &R::prefault_stack_kib).closed(0, 65536).unit("KiB");
  r.key("prefault_heap_kib", &R::prefault_heap_kib).closed(0, 1048576).unit("KiB");
  r.key("fifo_priority", &R::fifo_priority)
      .closed(0, 99)
      .doc("SCHED_FIFO priority of the loop thread (0 = normal scheduling)");
  r.key("cpu_affinity", &R::cpu_affinity)
      .closed(0, 1023)
      .doc("CPUs for the loop thread; empty = any");

  using M = MetricsConfig;
  b.section("daemon.metrics",
            "Prometheus (docs/metrics.md): walkerd.prom in the text format, for node_exporter's "
            "textfile collector; walkerd opens no port. The package makes the folder "
            "(tmpfiles.d) and links the file into node_exporter's default textfile directory.");
  auto m = b.keysOf([](auto& c) -> auto& { return c.daemon.metrics; });
  m.key("textfile_dir", &M::textfile_dir)
      .path()
      .doc(
          "folder of walkerd.prom (\"\" = none); missing or not writable: one warning, the "
          "failed writes counted");
  m.key("interval_s", &M::interval_s).closed(0.1, 3600.0).unit("s").doc("how often it is written");

  using Rec = RecordingConfig;
  b.section("daemon.recording",
            "MCAP recordings (docs/telemetry.md): every cycle, every raw IMU sample, the "
            "supervisor's events, the operator's commands, reloads and marks, for Foxglove, "
            "PlotJuggler, `walkerctl report` and tools/train_fall.py --recordings. On a walker "
            "walkerd records into dir unless daemon.telemetry_file names a file.");
  auto rec = b.keysOf([](auto& c) -> auto& { return c.daemon.recording; });
  rec.key("dir", &Rec::dir)
      .path()
      .doc(
          "folder of the recordings (\"\" = none; the unit's StateDirectory); missing or not "
          "writable: one warning, and the walker runs without recording");
  rec.key("max_file_mib", &Rec::max_file_mib)
      .closed(1, 65536)
      .unit("MiB")
      .doc("a file is closed and the next begun at this size");
  rec.key("max_file_s", &Rec::max_file_s).closed(10, 86400).unit("s").doc("... or after this long");
  rec.key("quota_mib", &Rec::quota_mib)
      .closed(1, 16777216)
      .unit("MiB")
      .doc("the oldest recordings are removed (counted, logged) to keep dir under this");
  rec.key("zstd_level", &Rec::zstd_level).closed(1, 19).doc("chunk compression (zstd's level)");
  rec.key("walker_id", &Rec::walker_id)
      .doc("this walker's name in the recordings (\"\" = the host's)");
  rec.key("patient_id", &Rec::patient_id)
      .doc("who walks: the recordings' patient (the trainer splits by it; \"\" = unknown)");
}

}  // namespace

void addDaemonKeys(Builder& b) {
  supervisorKeys(b);
  plausibilityKeys(b);
  fallPreventionKeys(b);
  motionKeys(b);
  processKeys(b);
}

}  // namespace walker::app::table
