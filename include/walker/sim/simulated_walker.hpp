#pragma once
// The in-process simulated walker: plant + patient + sensors on a virtual clock.
//
// Time advances only when the caller says so, in whole base ticks (default 2 kHz; the plant's
// RK4 step), so a run is as fast as the CPU allows and — everything random being drawn from one
// seed through util::Rng — bit-for-bit reproducible. Sensors fire on their own tick multiples
// (IMU 400 Hz, camera and IR 100 Hz by default) into fixed-capacity queues.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "walker/msg/messages.hpp"
#include "walker/sim/incoordination.hpp"
#include "walker/sim/patient.hpp"
#include "walker/sim/plant.hpp"
#include "walker/sim/recorded_imu.hpp"
#include "walker/sim/sensors.hpp"
#include "walker/util/ring_buffer.hpp"
#include "walker/util/rng.hpp"

namespace walker::sim {

struct SimParams {
  std::uint64_t seed = 1;
  int base_rate_hz = 2000;  // plant integration rate; sensor rates must divide it
  PlantParams plant;
  /// Draw the true COG offset r₀ uniformly in [min, max] (SPEC §3: [0.02, 0.08] m).
  bool randomize_cog = false;
  double cog_offset_min_m = 0.02;
  double cog_offset_max_m = 0.08;
  PlantState initial{Vec3(20.0, 0.0, 0.0), Vec3(0.0, 0.25, 0.0), Vec4::Zero()};
  PatientParams patient;
  /// Draw the patient's cadence uniformly in [1.8, 2.0] Hz instead of the configured one.
  bool randomize_cadence = true;
  /// Monte-Carlo runs (walkerctl scenario --runs): draw the true patient mass uniformly in
  /// [45, 90] kg, every sensor noise scaled by a factor in [0.5, 2] and the wheel friction in
  /// [1, 4] N·s/m — a patient and a plant the controller's model does not know.
  bool randomize_patient = false;
  IncoordinationParams incoordination;
  /// Set: the patient's event instead of the drawn one (the draw still happens, so the other
  /// streams are unchanged). A recorded patient's fall (kRecorded) or kNone for an activity.
  std::optional<IncoordinationEvent> event_override;
  SensorParams sensors;
  /// Set: the chest IMU plays this recording from sim time 0 (sample k at the k-th IMU tick,
  /// holding its last sample after the end) instead of ImuModel's synthetic samples; its rate
  /// must be sensors.imu.rate_hz. Runtime data (app::loadRecordedCases), not a TOML key.
  std::shared_ptr<const RecordedImuTrack> recorded_imu;
  /// Empty when valid, else the first problem, naming the field.
  std::string validate() const;
};

class SimulatedWalker {
 public:
  /// Throws std::invalid_argument (naming the field) for invalid parameters. `patient_path` is
  /// the path a leading patient (params.patient.leading) walks; it must outlive the walker.
  explicit SimulatedWalker(const SimParams& params, const path::Path* patient_path = nullptr);

  std::int64_t nowNs() const noexcept { return tick_ * tick_ns_; }
  double nowS() const noexcept { return static_cast<double>(nowNs()) * 1e-9; }
  std::int64_t tickNs() const noexcept { return tick_ns_; }

  /// Wheel-force command, held until the next one (what a CAN drive does).
  void command(const Vec4& force_n) noexcept { command_ = force_n; }

  /// Runs base ticks until nowNs() >= t_ns. False, with error() set, when the state stops
  /// being finite; the simulation then refuses to advance further.
  bool advanceTo(std::int64_t t_ns) noexcept;
  const std::string& error() const noexcept { return error_; }

  /// Oldest queued IMU sample; false when none is waiting.
  bool popImu(msg::ImuSample& out) noexcept { return imu_queue_.pop(out); }
  /// Newest camera sample since the last take; false when there is none.
  bool takePose(msg::RobotPoseSample& out) noexcept;
  /// Newest IR patient-speed sample since the last take; false when there is none.
  bool takePatientSpeed(msg::PatientSpeedSample& out) noexcept;
  /// IMU samples dropped because nobody drained the queue.
  std::uint64_t imuOverruns() const noexcept { return imu_queue_.overwritten(); }

  const Plant& plant() const noexcept { return plant_; }
  const Patient& patient() const noexcept { return patient_; }
  const ImuModel& imu() const noexcept { return imu_; }
  const SimParams& params() const noexcept { return params_; }

 private:
  static SimParams resolve(const SimParams& in, util::Rng& rng);
  void sampleSensors() noexcept;

  util::Rng rng_;
  SimParams params_;  // with the randomised values resolved
  Plant plant_;
  Patient patient_;
  ImuModel imu_;
  util::Rng camera_rng_;
  util::Rng ir_rng_;
  std::int64_t tick_ = 0;
  std::int64_t tick_ns_;
  int imu_every_;
  int camera_every_;
  int ir_every_;
  Vec4 command_ = Vec4::Zero();
  util::RingBuffer<msg::ImuSample, 64> imu_queue_;
  msg::RobotPoseSample pose_{};
  bool pose_fresh_ = false;
  msg::PatientSpeedSample speed_{};
  bool speed_fresh_ = false;
  std::string error_;
};

}  // namespace walker::sim
