#pragma once
// What only the simulator knows, one record per control cycle: the robot's true state, the
// forces the drives really applied, the patient's body. Scenarios score the controller against
// it (sim::TruthObserver); it is written beside the daemon's telemetry as FILE.truth.csv, never
// into it: the daemon's record holds only what the daemon measured. Columns: docs/telemetry.md.
#include <cstdint>

#include "walker/model/types.hpp"

namespace walker::sim {

struct TruthRecord {
  double t_s = 0.0;
  Vec3 pose = Vec3::Zero();  // true robot pose and velocity
  Vec3 velocity = Vec3::Zero();
  Vec4 force_applied = Vec4::Zero();  // what the drives did (N)
  Vec2 patient_position = Vec2::Zero();
  Vec3 patient_velocity = Vec3::Zero();  // true trunk vx, vy, yaw rate
  Vec3 walking_velocity = Vec3::Zero();  // the patient's walking velocity (trunk sway removed)
  double displacement_m = 0.0;           // |patient trunk − support point|
  double patient_speed_limit_mps = 0.0;  // what the patient's legs can do now
  std::uint8_t patient_phase = 0;        // sim::PatientState::Phase
};

template <typename Visitor>
void visitFields(const TruthRecord& r, Visitor&& v) {
  auto vec3 = [&](const char* x, const char* y, const char* th, const Vec3& a) {
    v(x, a.x());
    v(y, a.y());
    v(th, a.z());
  };
  v("t_s", r.t_s);
  vec3("x", "y", "th", r.pose);
  vec3("vx", "vy", "vth", r.velocity);
  v("f1", r.force_applied[0]);
  v("f2", r.force_applied[1]);
  v("f3", r.force_applied[2]);
  v("f4", r.force_applied[3]);
  v("patient_x", r.patient_position.x());
  v("patient_y", r.patient_position.y());
  vec3("patient_vx", "patient_vy", "patient_vth", r.patient_velocity);
  vec3("walk_vx", "walk_vy", "walk_vth", r.walking_velocity);
  v("displacement_m", r.displacement_m);
  v("patient_speed_limit_mps", r.patient_speed_limit_mps);
  v("patient_phase", static_cast<double>(r.patient_phase));
}

}  // namespace walker::sim
