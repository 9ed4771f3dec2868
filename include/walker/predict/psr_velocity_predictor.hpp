#pragma once
// The patient's velocity over the MPC horizon (SPEC §2 step 4, §5; the FALL_GUARD reference):
// three PSR axes, each pairing the IMU angular rate about a world axis with the patient's
// velocity along it (docs/psr.md, "Frames"):
//     axis x: X = ω_x (world), Y = v_x      axis y: X = ω_y (world), Y = v_y
//     axis θ: X = ω_z (world), Y = ω_patient (yaw rate from the IR sensor)
// The IMU measures its rate in the chest's body frame; worldAngularRate() rotates it with the
// IMU's own attitude so that both members of a pair live in the frame the MPC works in.
//
// Real-time path: push() once per control cycle with the newest IR velocity and the IMU rate
// decimated to the loop rate, then predict() into caller storage of N_p Vec3. τ and k arrive
// from the re-estimation thread as a PsrParameters value (util::SeqLock hand-over); until the
// first one they are the configured defaults.
#include <array>
#include <cstddef>
#include <span>

#include "walker/model/types.hpp"
#include "walker/predict/psr_predictor.hpp"

namespace walker::predict {

/// τ and k of the three axes as the re-estimation thread hands them over (trivially copyable).
struct PsrParameters {
  std::array<PsrEmbedding, 3> axes{};
  std::array<bool, 3> valid{};  // false: the estimate failed, the axis keeps what it has
};

struct PsrVelocityPrediction {
  std::array<PsrAxisResult, 3> axes{};
  bool fell_back = true;  // some axis predicted persistence (see its status)
};

/// Body-frame angular rate → world frame, with the IMU's roll, pitch, yaw (ZYX, the WitMotion
/// convention of msg::ImuSample::angle_rad): ω_world = R_z(ψ) R_y(θ) R_x(φ) ω_body.
Vec3 worldAngularRate(const Vec3& gyro_body, const Vec3& roll_pitch_yaw) noexcept;

template <std::size_t Capacity>
class PsrVelocityPredictor {
 public:
  PsrVelocityPredictor(const PsrOptions& options, const PsrParameters& initial) noexcept
      : axes_{PsrAxisPredictor<Capacity>(options), PsrAxisPredictor<Capacity>(options),
              PsrAxisPredictor<Capacity>(options)} {
    apply(initial);
  }

  /// Takes the axes marked valid; returns how many were accepted.
  int apply(const PsrParameters& p) noexcept {
    int accepted = 0;
    for (std::size_t a = 0; a < 3; ++a)
      if (p.valid[a] && axes_[a].setEmbedding(p.axes[a])) ++accepted;
    return accepted;
  }

  /// One control cycle's sample: angular rate (world, rad/s) and patient velocity (world vx,
  /// vy m/s, ω rad/s). A non-finite component drops that axis' sample (counted per axis).
  void push(const Vec3& angular_rate_world, const Vec3& patient_velocity) noexcept {
    for (int a = 0; a < 3; ++a)
      axes_[static_cast<std::size_t>(a)].push(angular_rate_world[a], patient_velocity[a]);
  }

  /// Predicted patient velocity for the next horizon.size() ≤ kPsrMaxHorizon cycles.
  PsrVelocityPrediction predict(std::span<Vec3> horizon) noexcept {
    PsrVelocityPrediction out;
    out.fell_back = false;
    const std::size_t n = std::min(horizon.size(), static_cast<std::size_t>(kPsrMaxHorizon));
    for (std::size_t a = 0; a < 3; ++a) {
      out.axes[a] = axes_[a].predict(std::span<double>(scratch_.data(), n));
      out.fell_back = out.fell_back || out.axes[a].fellBack();
      for (std::size_t h = 0; h < n; ++h)
        horizon[h][static_cast<Eigen::Index>(a)] = scratch_[h];
    }
    return out;
  }

  const PsrAxisPredictor<Capacity>& axis(std::size_t a) const noexcept { return axes_[a]; }

 private:
  std::array<PsrAxisPredictor<Capacity>, 3> axes_;
  std::array<double, kPsrMaxHorizon> scratch_{};
};

}  // namespace walker::predict
