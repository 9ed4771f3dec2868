#pragma once
// The interface every wheel-force controller implements (tracking, MPC, ILC), so the loop and
// the supervisor can switch between them: same inputs, same wheel-force output, same limits.
#include <cstdint>
#include <span>

#include "walker/model/types.hpp"
#include "walker/path/path.hpp"

namespace walker::control {

/// One cycle's inputs. The reference is either the path (`desired` at `t_s`; a controller that
/// looks ahead evaluates its path at t_s + iT) or, when `velocity_horizon` is not empty, a
/// velocity to follow: ξ_r(k + i) = velocity_horizon[i], i = 0..N (FALL_GUARD follows the
/// patient's predicted velocity, a controlled stop a deceleration ramp). The horizon travels in
/// the input, so a controller never uses one that was meant for another cycle.
struct ControllerInput {
  double t_s = 0.0;                        // time since the reference started (mode entry)
  double dt_s = 0.01;                      // loop period
  Vec3 pose = Vec3::Zero();                // measured robot pose (world)
  Vec3 velocity = Vec3::Zero();            // measured robot velocity ξ (world)
  path::PathSample desired;                // reference pose/velocity/acceleration for this cycle
  std::span<const Vec3> velocity_horizon;  // non-empty: follow this velocity instead of the path
  Vec3 patient_velocity = Vec3::Zero();    // measured patient velocity (world)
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
