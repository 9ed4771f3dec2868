#pragma once
// The fall network's input channels (issue 14, feature set 1), computed once per model step from
// the step's body-frame average, in double, with a state that restarts with the predictor.
// tools/fall/features.py is the same computation for training; the two are held together by the
// committed test vectors (tests/predict/test_fall_vectors.cpp).
//
//   0–2 acc (m/s²)   3–5 rate (rad/s)   6 |acc|   7 |rate|
//   8 jerk = |acc_k − acc_{k−1}| · rate_hz (0 at the first step)
//   9 tilt = angle between body z and gravity, gravity being the exponential average of acc
//     with time constant kTiltTauS (it starts at the first step's acc)
#include <cmath>

#include <Eigen/Core>

namespace walker::predict {

class FallFeatures {
 public:
  static constexpr int kRaw = 6;
  static constexpr int kChannels = 10;
  static constexpr int kFeatureSet = 1;  // what the model file names it (formats 2, 3)
  static constexpr int kTiltChannel = 9;
  static constexpr double kTiltTauS = 0.25;  // s: slower than a step, faster than a fall
  using Raw = Eigen::Matrix<double, kRaw, 1>;
  using Channels = Eigen::Matrix<double, kChannels, 1>;

  explicit FallFeatures(double rate_hz) noexcept
      : rate_hz_(rate_hz), alpha_(1.0 - std::exp(-1.0 / (kTiltTauS * rate_hz))) {}

  /// Back to the start of a sequence: the next step has no predecessor.
  void reset() noexcept { started_ = false; }

  /// The channels of one model step.
  const Channels& step(const Raw& x) noexcept {
    const Eigen::Vector3d acc = x.head<3>();
    if (started_) {
      gravity_ += alpha_ * (acc - gravity_);
    } else {
      gravity_ = acc;
      previous_ = acc;
      started_ = true;
    }
    out_.head<kRaw>() = x;
    out_(6) = acc.norm();
    out_(7) = x.tail<3>().norm();
    out_(8) = (acc - previous_).norm() * rate_hz_;
    out_(kTiltChannel) = std::atan2(gravity_.head<2>().norm(), gravity_(2));
    previous_ = acc;
    return out_;
  }

 private:
  double rate_hz_;
  double alpha_;
  bool started_ = false;
  Eigen::Vector3d previous_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gravity_ = Eigen::Vector3d::Zero();
  Channels out_ = Channels::Zero();
};

}  // namespace walker::predict
