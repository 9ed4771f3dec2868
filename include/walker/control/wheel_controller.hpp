#pragma once
// The interface every wheel-force controller implements (tracking, MPC, ILC), so the loop and
// the supervisor can switch between them: same inputs, same wheel-force output, same limits.
#include <cstdint>

#include "walker/model/types.hpp"
#include "walker/path/path.hpp"

namespace walker::control {

struct ControllerInput {
  double t_s = 0.0;
  double dt_s = 0.01;                    // loop period
  Vec3 pose = Vec3::Zero();              // measured robot pose (world)
  Vec3 velocity = Vec3::Zero();          // measured robot velocity ξ (world)
  path::PathSample desired;              // reference pose/velocity/acceleration for this cycle
  Vec3 patient_velocity = Vec3::Zero();  // measured patient velocity (world)
};

enum class ControlStatus : std::uint8_t {
  kOk = 0,
  kInvalidInput = 1,  // a non-finite input: the output ramps towards zero force
  kSolverFailed = 2,  // the optimiser did not deliver: the output holds the last command
};

const char* toString(ControlStatus s) noexcept;

struct ControllerOutput {
  Vec4 force_n = Vec4::Zero();
  ControlStatus status = ControlStatus::kOk;
};

class WheelController {
 public:
  virtual ~WheelController() = default;
  /// One control cycle. Allocation-free, lock-free, never throws.
  virtual ControllerOutput update(const ControllerInput& in) noexcept = 0;
  /// Forget internal state; `applied_force` is what the wheels currently push.
  virtual void reset(const Vec4& applied_force) noexcept = 0;
  virtual const char* name() const noexcept = 0;
};

}  // namespace walker::control
