#pragma once
// One record per control cycle (SPEC §2 step 8). The field list below is the single source of
// the telemetry format: the CSV header, the CSV rows and any later binary form all come from
// visitFields(), so they cannot drift apart. Columns are documented in docs/telemetry.md.
#include <cstdint>

#include "walker/model/types.hpp"

namespace walker::telemetry {

struct TelemetryRecord {
  double t_s = 0.0;
  std::uint8_t mode = 0;             // control::Mode
  std::uint8_t control_status = 0;   // control::ControlStatus
  Vec3 ref_pose = Vec3::Zero();      // prescribed path x_d
  Vec3 ref_velocity = Vec3::Zero();  // ẋ_d
  Vec3 pose = Vec3::Zero();          // robot, true (simulator) or best estimate (daemon)
  Vec3 velocity = Vec3::Zero();
  Vec3 measured_pose = Vec3::Zero();  // what the controller saw
  Vec3 measured_velocity = Vec3::Zero();
  Vec4 force_command = Vec4::Zero();  // N
  Vec4 force_applied = Vec4::Zero();  // N, what the drives did (simulator only)
  Vec2 patient_position = Vec2::Zero();
  Vec3 patient_velocity = Vec3::Zero();           // true trunk vx, vy, yaw rate
  Vec3 patient_velocity_measured = Vec3::Zero();  // IR sensor
  // Chest IMU decimated to the loop rate: mean of the samples of the cycle (body frame FLU), so
  // consumers at the loop rate (PSR) see an anti-aliased rate; attitude of the newest sample.
  Vec3 imu_accel = Vec3::Zero();       // specific force, m/s²
  Vec3 imu_gyro = Vec3::Zero();        // angular rate, rad/s
  Vec3 imu_angle = Vec3::Zero();       // roll, pitch, yaw (rad) from the IMU's attitude filter
  Vec3 imu_gyro_world = Vec3::Zero();  // angular rate rotated to the world frame (PSR input)
  double displacement_m = 0.0;         // |patient trunk − support point|
  double patient_speed_limit_mps = 0.0;
  std::uint8_t patient_phase = 0;  // sim::PatientState::Phase
  double fall_probability = 0.0;   // fall predictor output (0 until one runs)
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
  v("t_s", r.t_s);
  v("mode", static_cast<double>(r.mode));
  v("control_status", static_cast<double>(r.control_status));
  vec3("ref_x", "ref_y", "ref_th", r.ref_pose);
  vec3("ref_vx", "ref_vy", "ref_vth", r.ref_velocity);
  vec3("x", "y", "th", r.pose);
  vec3("vx", "vy", "vth", r.velocity);
  vec3("meas_x", "meas_y", "meas_th", r.measured_pose);
  vec3("meas_vx", "meas_vy", "meas_vth", r.measured_velocity);
  vec4("f1_cmd", "f2_cmd", "f3_cmd", "f4_cmd", r.force_command);
  vec4("f1", "f2", "f3", "f4", r.force_applied);
  v("patient_x", r.patient_position.x());
  v("patient_y", r.patient_position.y());
  vec3("patient_vx", "patient_vy", "patient_vth", r.patient_velocity);
  vec3("patient_meas_vx", "patient_meas_vy", "patient_meas_vth", r.patient_velocity_measured);
  vec3("imu_ax", "imu_ay", "imu_az", r.imu_accel);
  vec3("imu_gx", "imu_gy", "imu_gz", r.imu_gyro);
  vec3("imu_roll", "imu_pitch", "imu_yaw", r.imu_angle);
  vec3("imu_wx", "imu_wy", "imu_wz", r.imu_gyro_world);
  v("displacement_m", r.displacement_m);
  v("patient_speed_limit_mps", r.patient_speed_limit_mps);
  v("patient_phase", static_cast<double>(r.patient_phase));
  v("fall_probability", r.fall_probability);
}

/// Where the loop hands its records (a file writer, a ring buffer, a test's vector).
class TelemetrySink {
 public:
  virtual ~TelemetrySink() = default;
  virtual void publish(const TelemetryRecord& record) = 0;
};

}  // namespace walker::telemetry
