#pragma once
// One record per control cycle (SPEC §2 step 8): what the daemon knew and did, and nothing
// else — the simulator's truth (true pose, applied forces, the patient's body) is not the
// daemon's to know and lives in sim::TruthRecord. The field list below is the single source of
// the telemetry format: the CSV header, the CSV rows and the binary file all come from
// visitFields(), so they cannot drift apart. Columns are documented in docs/telemetry.md.
#include <cstdint>

#include "walker/model/types.hpp"

namespace walker::telemetry {

struct TelemetryRecord {
  double t_s = 0.0;        // the cycle's deadline on the loop clock
  std::uint8_t mode = 0;   // control::Mode
  std::uint8_t phase = 0;  // control::StopPhase
  std::uint8_t armed = 0;
  std::uint8_t cause = 0;             // control::Cause of the latest transition
  std::uint8_t control_status = 0;    // control::ControlStatus
  Vec3 ref_pose = Vec3::Zero();       // the reference followed (joined path; a velocity reference
  Vec3 ref_velocity = Vec3::Zero();   //  leaves the pose at the measured one)
  Vec3 measured_pose = Vec3::Zero();  // camera
  Vec3 measured_velocity = Vec3::Zero();
  Vec4 force_command = Vec4::Zero();              // N
  std::uint8_t enable = 0;                        // the drives were told to apply it
  Vec4 wheel_speed = Vec4::Zero();                // drive feedback, rim speed m/s
  Vec3 patient_velocity_measured = Vec3::Zero();  // IR sensor
  // Chest IMU decimated to the loop rate: mean of the samples of the cycle (body frame FLU), so
  // consumers at the loop rate (PSR) see an anti-aliased rate; attitude of the newest sample.
  Vec3 imu_accel = Vec3::Zero();       // specific force, m/s²
  Vec3 imu_gyro = Vec3::Zero();        // angular rate, rad/s
  Vec3 imu_angle = Vec3::Zero();       // roll, pitch, yaw (rad) from the IMU's attitude filter
  Vec3 imu_gyro_world = Vec3::Zero();  // angular rate rotated to the world frame (PSR input)
  std::uint8_t imu_samples = 0;        // IMU samples that arrived in the cycle
  double fall_probability = 0.0;       // fall predictor output
  std::uint8_t fall_alarm = 0;         // the fall trigger's sources (control::FallSource bits)
  std::uint8_t risk_tier = 0;          // control::Tier: 0 none, 1 caution, 2 fall_guard
  std::uint8_t risk_sources = 0;       // the FallSource bits that hold the tier
  Vec3 psr_velocity = Vec3::Zero();    // the patient's velocity PSR predicts at the horizon's end
  // Ages of the newest sample of each input (s) at the cycle; +inf before the first one.
  double imu_age_s = 0.0;
  double speed_age_s = 0.0;
  double pose_age_s = 0.0;
  double drive_age_s = 0.0;
  std::uint16_t solver_iterations = 0;  // the MPC's QP working-set changes this cycle
};

/// Calls v(name, value) for every column in order; vectors expand to name_x, name_y, name_th
/// (or name_1..4 for wheel forces).
template <typename Visitor>
void visitFields(const TelemetryRecord& r, Visitor&& v) {
  auto vec3 = [&](const char* x, const char* y, const char* th, const Vec3& a) {
    v(x, a.x());
    v(y, a.y());
    v(th, a.z());
  };
  auto vec4 = [&](const char* a, const char* b, const char* c, const char* d, const Vec4& f) {
    v(a, f[0]);
    v(b, f[1]);
    v(c, f[2]);
    v(d, f[3]);
  };
  auto u8 = [&](const char* name, std::uint8_t x) { v(name, static_cast<double>(x)); };
  v("t_s", r.t_s);
  u8("mode", r.mode);
  u8("phase", r.phase);
  u8("armed", r.armed);
  u8("cause", r.cause);
  u8("control_status", r.control_status);
  vec3("ref_x", "ref_y", "ref_th", r.ref_pose);
  vec3("ref_vx", "ref_vy", "ref_vth", r.ref_velocity);
  vec3("meas_x", "meas_y", "meas_th", r.measured_pose);
  vec3("meas_vx", "meas_vy", "meas_vth", r.measured_velocity);
  vec4("f1_cmd", "f2_cmd", "f3_cmd", "f4_cmd", r.force_command);
  u8("enable", r.enable);
  vec4("wheel_v1", "wheel_v2", "wheel_v3", "wheel_v4", r.wheel_speed);
  vec3("patient_meas_vx", "patient_meas_vy", "patient_meas_vth", r.patient_velocity_measured);
  vec3("imu_ax", "imu_ay", "imu_az", r.imu_accel);
  vec3("imu_gx", "imu_gy", "imu_gz", r.imu_gyro);
  vec3("imu_roll", "imu_pitch", "imu_yaw", r.imu_angle);
  vec3("imu_wx", "imu_wy", "imu_wz", r.imu_gyro_world);
  u8("imu_samples", r.imu_samples);
  v("fall_probability", r.fall_probability);
  u8("fall_alarm", r.fall_alarm);
  u8("risk_tier", r.risk_tier);
  u8("risk_sources", r.risk_sources);
  vec3("psr_vx", "psr_vy", "psr_vth", r.psr_velocity);
  v("imu_age_s", r.imu_age_s);
  v("speed_age_s", r.speed_age_s);
  v("pose_age_s", r.pose_age_s);
  v("drive_age_s", r.drive_age_s);
  v("solver_iterations", static_cast<double>(r.solver_iterations));
}

/// Where the loop hands its records (a file writer, a ring buffer, a test's vector).
class TelemetrySink {
 public:
  virtual ~TelemetrySink() = default;
  virtual void publish(const TelemetryRecord& record) = 0;
};

}  // namespace walker::telemetry
