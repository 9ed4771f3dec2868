#pragma once
// One control cycle of walkerd (SPEC §2 steps 1–8) on plain structs: the same code for the
// daemon on a real walker, the daemon against walkersim, and every in-process scenario.
//
//   1. IMU samples       → fall predictor (one push per sample) and the loop-rate decimation
//   2. UDP               → the patient's speed (IR), the robot's pose (camera), with their ages
//   3. CAN               → drive feedback, status, faults
//   4. PSR               → history of (IMU rate, patient velocity), prediction over the horizon
//   5. supervisor        → mode and stop phase (control/supervisor.hpp); the risk tier
//                          (control/risk_tier.hpp): NONE, CAUTION or FALL_GUARD
//   6. the mode's reference and controller → wheel-force limits
//   7. (the loop writes the command to the bus)
//   8. telemetry record
//
// The loop around it (src/app/control_loop.hpp) owns the clock, the devices and the timing: it
// drains the HAL into a CycleInput, calls step(), writes the output to the drives and hands the
// record to the non-real-time side. step() allocates nothing, locks nothing, blocks on nothing
// and never throws; everything it needs is built by the constructor.
//
// Mode by mode, what drives the wheels (docs/supervisor.md has the whole table):
//   TRACK       the TRACK controller (MPC or tracking-only) on the joined prescription
//   ACTIVE      the iterative learning controller (paper 001) on the joined prescription
//   FALL_GUARD  the TRACK controller on a velocity horizon: the patient's measured velocity
//               now, then what `guard` says (PSR's prediction by default)
//
// TRACK and ACTIVE follow the prescription on a paced clock (control/paced_reference.hpp) that
// waits for a patient who lags and eases while the risk tier is CAUTION; FALL_GUARD is entered on
// any source of the fall trigger (control/fall_trigger.hpp), the fall predictor's alarm among
// them.
//   braking     the TRACK controller on a velocity horizon that ramps the walker's velocity
//               down to zero at the stop deceleration, planned afresh every cycle; without a
//               fresh velocity measurement the forces are released instead
//   releasing   forces ramp to zero at the rate limit;   released: zero force, drives disabled
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "walker/control/fall_trigger.hpp"
#include "walker/control/force_limits.hpp"
#include "walker/control/ilc_controller.hpp"
#include "walker/control/input_plausibility.hpp"
#include "walker/control/mpc_controller.hpp"
#include "walker/control/paced_reference.hpp"
#include "walker/control/reference_join.hpp"
#include "walker/control/risk_tier.hpp"
#include "walker/control/supervisor.hpp"
#include "walker/control/tracking_controller.hpp"
#include "walker/model/robot_model.hpp"
#include "walker/msg/messages.hpp"
#include "walker/predict/fall_predictor.hpp"
#include "walker/predict/psr_velocity_predictor.hpp"
#include "walker/telemetry/telemetry_record.hpp"

namespace walker::cycle {

/// Receipt time of an input that never arrived.
inline constexpr std::int64_t kNeverNs = std::numeric_limits<std::int64_t>::min();
/// IMU samples one cycle takes (more wait in the HAL for the next cycle).
inline constexpr std::size_t kMaxImuPerCycle = 64;
/// PSR history capacity per axis: psr.history_s × loop rate must fit (4 s at 1 kHz).
inline constexpr std::size_t kPsrCapacity = 4096;

/// What the drives and the bus reported, as of this cycle (hal::DriveLink's report).
struct DriveInput {
  Vec4 wheel_speed_mps = Vec4::Zero();
  std::int64_t feedback_ns = kNeverNs;  // receipt of the newest DriveFeedback
  std::uint8_t state = 0;               // protocol::DriveState of the newest DriveStatus
  std::uint8_t faults = 0;              // its fault bits
  std::uint64_t fault_frames = 0;       // DriveFault frames received so far
  bool bus_ok = true;                   // the bus is neither off nor down
};

/// Cumulative error counters of the links; the cycle counts what is new.
struct LinkErrorCounts {
  std::uint64_t imu_checksum = 0;  // WitMotion packets that failed their checksum
  std::uint64_t udp_corrupt = 0;   // the sensors' own datagrams with a bad CRC (not forged ones)
  std::uint64_t can_error_frames = 0;
};

struct CycleInput {
  std::int64_t deadline_ns = 0;         // the cycle's deadline: its time on the loop clock
  std::int64_t now_ns = 0;              // when the inputs were drained: their ages are from here
  std::span<const msg::ImuSample> imu;  // samples since the last cycle, oldest first
  msg::PatientSpeedSample speed{kNeverNs, Vec3::Zero()};  // newest; t_ns = receipt
  msg::RobotPoseSample pose{kNeverNs, Vec3::Zero(), Vec3::Zero()};
  DriveInput drives;
  LinkErrorCounts link_errors;
  control::OperatorCommand command = control::OperatorCommand::kNone;
  bool overrun = false;                         // the loop missed its deadline
  const predict::PsrParameters* psr = nullptr;  // new τ, k from the re-estimation, if any
};

struct CycleOutput {
  Vec4 force_n = Vec4::Zero();
  bool enable = false;  // the drives may apply force_n
  control::SupervisorDecision decision;
  telemetry::TelemetryRecord record;
  bool fall_onset = false;        // the fall alarm was raised this cycle
  bool learning_updated = false;  // ACTIVE: a repetition completed; learning() holds it
};

enum class TrackControllerKind : std::uint8_t { kMpc, kTracking };

/// What FALL_GUARD follows after the patient's measured velocity of now, over the horizon.
enum class GuardReference : std::uint8_t {
  kPsr,          // PSR's prediction (paper 000 §2.2)
  kPersistence,  // the measured velocity, held
  kBlend,        // the mean of the two
  kDecel,        // the measured velocity, decelerating to a stop at guard_decel_mps2
};
/// "psr", "persistence", "blend", "decel"; false for another name.
bool parseGuardReference(const std::string& name, GuardReference& out) noexcept;

struct StopLimits {
  double decel_mps2 = 0.5;
  double angular_decel_rps2 = 0.5;
  // Standing still: the velocity, low-passed over at_rest_filter_s (sensor noise alone — the IR
  // rate's 0.02 rad/s — would otherwise never let a patient lying on the floor be at rest),
  // below these.
  double at_rest_speed_mps = 0.02;
  double at_rest_rate_rps = 0.02;
  double at_rest_filter_s = 0.2;
};

/// Everything a cycle is built from (src/app/cycle_setup.hpp fills it from the configuration).
struct CycleSetup {
  double rate_hz = 100.0;
  double imu_rate_hz = 400.0;  // the IMU's nominal output rate: spaces a cycle's samples
  model::RobotParams robot;
  control::ForceLimits limits;
  TrackControllerKind track = TrackControllerKind::kMpc;
  control::MpcParams mpc;
  control::TrackingGains tracking;
  control::ActiveTrainingParams active;
  control::SupervisorParams supervisor;
  control::JoinLimits join;
  control::PacingParams pacing;
  control::FallTriggerParams trigger;
  control::CautionParams caution;
  control::PlausibilityParams plausibility;  // the camera's pose jumps, the drives' feedback
  GuardReference guard = GuardReference::kPsr;
  double guard_decel_mps2 = 0.1;  // FALL_GUARD: the envelope falls at this rate
  StopLimits stop;
  predict::PsrOptions psr;
  predict::PsrParameters psr_initial;
  std::optional<predict::FallModel> fall_model;  // none: the walker refuses to move
  predict::FallPredictorConfig fall;
  std::unique_ptr<path::Path> path;  // the prescription
};

class ControlCycle {
 public:
  /// Builds every stage; throws std::invalid_argument naming the problem (never later).
  explicit ControlCycle(CycleSetup setup);
  ControlCycle(const ControlCycle&) = delete;
  ControlCycle& operator=(const ControlCycle&) = delete;

  /// One period. Allocation-free, lock-free, never throws.
  const CycleOutput& step(const CycleInput& received) noexcept;

  const control::Supervisor& supervisor() const noexcept { return supervisor_; }
  control::Supervisor& supervisor() noexcept { return supervisor_; }
  const predict::FallPredictor* fallPredictor() const noexcept { return fall_ ? &*fall_ : nullptr; }
  const control::IlcController& ilc() const noexcept { return ilc_; }
  control::IlcController& ilc() noexcept { return ilc_; }
  const control::MpcController& mpc() const noexcept { return mpc_; }
  control::MpcController& mpc() noexcept { return mpc_; }
  const control::ReferenceJoin& join() const noexcept { return join_; }
  const control::PacedReference& pacing() const noexcept { return paced_; }
  const control::FallTrigger& trigger() const noexcept { return trigger_; }
  const control::RiskTier& risk() const noexcept { return risk_; }
  const path::Path& prescription() const noexcept { return *prescription_; }
  const control::ForceLimits& limits() const noexcept { return limits_; }
  const CycleOutput& output() const noexcept { return out_; }
  /// Camera poses refused as implausible (control/input_plausibility.hpp).
  std::uint64_t posesRefused() const noexcept { return pose_check_.refused(); }
  /// The drives' feedback against the camera's velocity, max over the wheels, m/s (the last
  /// period both were fresh).
  double driveDisagreementMps() const noexcept { return drive_check_.disagreementMps(); }
  /// Cycles whose controller's solve failed (control_status 2).
  std::uint64_t solverFailures() const noexcept { return solver_failures_; }
  double periodS() const noexcept { return dt_; }

 private:
  ControlCycle(CycleSetup setup, int);  // on a checked setup
  struct ImuStage {
    int count = 0;
    bool non_finite = false;
  };
  struct Ages {
    double imu_s, speed_s, pose_s, drive_s;
  };
  /// The velocity (and pose) the controller and the supervisor judge the walker by.
  struct Motion {
    Vec3 pose = Vec3::Zero();
    Vec3 velocity = Vec3::Zero();
    bool fresh = false;  // from a fresh camera sample or fresh wheel odometry
  };

  const CycleInput& screenPose(const CycleInput& received) noexcept;
  ImuStage takeImu(const CycleInput& in) noexcept;
  Ages agesOf(const CycleInput& in) const noexcept;
  void predictPatient(const CycleInput& in) noexcept;
  void watchPatient(const CycleInput& in, const Ages& ages, const Motion& motion) noexcept;
  void gradeRisk(const ImuStage& imu, const Ages& ages,
                 const control::SupervisorDecision& d) noexcept;
  Motion motionOf(const CycleInput& in, const Ages& ages) const noexcept;
  control::SupervisorInput health(const CycleInput& in, const ImuStage& imu, const Ages& ages,
                                  const Motion& motion) noexcept;
  void begin(const CycleInput& in, const control::SupervisorDecision& d,
             const Motion& motion) noexcept;
  control::ControllerOutput drive(const CycleInput& in, const control::SupervisorDecision& d,
                                  const Motion& motion) noexcept;
  control::WheelController& controllerFor(control::Mode m) noexcept;
  control::ControllerOutput run(control::WheelController& c,
                                const control::ControllerInput& in) noexcept;
  void guardHorizon(double since_entry_s) noexcept;
  void brakingHorizon(const Vec3& from) noexcept;
  void record(const CycleInput& in, const ImuStage& imu, const Ages& ages, const Motion& motion,
              const control::ControllerOutput& u) noexcept;

  double dt_;
  double imu_period_ns_;
  model::RobotModel model_;
  std::unique_ptr<path::Path> prescription_;
  control::ForceLimits limits_;
  StopLimits stop_;
  control::ReferenceJoin join_;
  control::PacedReference paced_;  // the join on the patient's pace: what TRACK/ACTIVE follow
  control::FallTrigger trigger_;
  control::RiskTier risk_;
  GuardReference guard_;
  double guard_decel_mps2_;
  std::unique_ptr<control::MpcController> mpc_owner_;  // ~1.6 MB of QP storage: on the heap
  control::MpcController& mpc_;
  control::TrackingController tracking_;
  control::IlcController ilc_;
  control::WheelController* track_;  // the TRACK controller: &mpc_ or &tracking_
  control::Supervisor supervisor_;
  std::optional<predict::FallPredictor> fall_;
  predict::PsrVelocityPredictor<kPsrCapacity> psr_;
  control::PosePlausibility pose_check_;
  control::DriveAgreement drive_check_;
  int np_;

  // Held between cycles.
  CycleInput screened_;  // this cycle's input with the last plausible camera pose
  msg::RobotPoseSample pose_{kNeverNs, Vec3::Zero(), Vec3::Zero()};  // the last plausible pose
  std::int64_t pose_seen_ns_ = kNeverNs;  // receipt of the newest pose judged
  std::uint64_t solver_failures_ = 0;
  std::int64_t imu_last_ns_ = kNeverNs;  // the newest sample's (spaced) time
  std::int64_t imu_received_ns_ = kNeverNs;
  Vec3 imu_accel_ = Vec3::Zero(), imu_gyro_ = Vec3::Zero(), imu_angle_ = Vec3::Zero(),
       imu_gyro_world_ = Vec3::Zero();
  LinkErrorCounts last_errors_;
  std::uint64_t last_fault_frames_ = 0;
  control::ControlStatus last_status_ = control::ControlStatus::kOk;
  bool last_non_finite_ = false;
  Vec4 force_ = Vec4::Zero();  // the last command
  control::WheelController* last_controller_ = nullptr;
  std::int64_t mode_start_ns_ = 0;  // entry of the current mode (or braking)
  Vec3 brake_from_ = Vec3::Zero();  // the velocity this cycle's braking ramp starts from
  Vec3 last_pose_ = Vec3::Zero();   // the newest camera pose (braking on odometry uses it)
  Vec3 walker_lp_ = Vec3::Zero();   // low-passed velocities for "at rest"
  Vec3 patient_lp_ = Vec3::Zero();
  bool repetition_done_ = false;
  control::Cause last_cause_ = control::Cause::kNone;
  std::array<Vec3, control::kMpcMaxPredictionHorizon + 1> horizon_{};    // patient: ξ(k..k+N_p)
  std::array<Vec3, control::kMpcMaxPredictionHorizon + 1> guard_ref_{};  // FALL_GUARD's reference
  std::array<Vec3, control::kMpcMaxPredictionHorizon + 1> brake_{};      // braking ramp
  double guard_speed0_ = 0.0;  // FALL_GUARD's envelope at entry
  double guard_rate0_ = 0.0;
  std::array<Vec3, control::kMpcMaxPredictionHorizon> psr_out_{};
  control::ControllerInput ci_;  // what the controller got this cycle
  CycleOutput out_;
};

}  // namespace walker::cycle
