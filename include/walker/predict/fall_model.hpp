#pragma once
// A trained fall model as plain data: what the model file holds (src/app/fall_model_file.cpp
// reads it; docs/fall_predictor.md describes the format), handed to the pure predictor. The
// network's sizes are compile-time constants of this build; a model of other sizes is refused
// by validate() with a message naming the mismatching shape.
#include <array>
#include <string>
#include <vector>

#include "walker/predict/fall_ensemble.hpp"
#include "walker/predict/fall_features.hpp"
#include "walker/predict/fall_network.hpp"

namespace walker::predict {

// The sizes this build's real-time predictor is compiled for (SPEC §4: 32/32, W = 0.5 s at the
// 50 Hz model rate; issue 21: an optional convolutional front end and an ensemble of members).
// Changing them means retraining with the same sizes (tools/train_fall.py's defaults).
inline constexpr int kFallInputs = FallFeatures::kChannels;  // fall_features.hpp
inline constexpr int kFallConvChannels = 0;                  // 0: no convolutional front end
inline constexpr int kFallConvKernel = 0;
inline constexpr int kFallHidden1 = 32;
inline constexpr int kFallHidden2 = 32;
inline constexpr int kFallAttention = 32;
inline constexpr int kFallWindow = 25;
inline constexpr int kFallMembers = 4;
using FallMemberNetwork = FallNetwork<kFallInputs, kFallHidden1, kFallHidden2, kFallAttention,
                                      kFallWindow, kFallConvChannels, kFallConvKernel>;
using ShippedFallNetwork = FallEnsemble<kFallMembers, FallMemberNetwork>;

/// An alarm rule (SPEC §4): P ≥ threshold for debounce_s raises it; P below release_threshold
/// for release_s clears it (hysteresis). Issue 21: the model file carries two, chosen on
/// validation by the product rule — FALL_GUARD's (FALL_PREDICTED) and CAUTION's.
struct FallAlarmParams {
  double threshold = 0.5;
  double debounce_s = 0.0;
  double release_threshold = 0.25;
  double release_s = 1.0;
  /// Empty when usable; else a message naming the field.
  std::string validate() const;
};

struct FallModel {
  int inputs = kFallInputs;
  int hidden1 = kFallHidden1;
  int hidden2 = kFallHidden2;
  int attention = kFallAttention;
  int window = kFallWindow;
  int classes = 2;
  int conv_channels = kFallConvChannels;
  int conv_kernel = kFallConvKernel;
  int members = kFallMembers;
  int feature_set = FallFeatures::kFeatureSet;
  double tilt_tau_s = FallFeatures::kTiltTauS;
  double rate_hz = 50.0;                           // model steps per second
  FallAlarmParams guard;                           // FALL_GUARD's operating point: FALL_PREDICTED
  FallAlarmParams caution{0.25, 0.0, 0.125, 1.0};  // CAUTION's: a lower threshold
  std::array<double, kFallInputs> mean{};          // per-channel normalisation: (x − mean) / std
  std::array<double, kFallInputs> std = [] {
    std::array<double, kFallInputs> ones{};
    ones.fill(1.0);
    return ones;
  }();
  std::vector<float> weights;  // ShippedFallNetwork::Weights::kCount values, file order
  std::string metadata;        // training provenance (JSON text), informational

  /// Empty when this build can run the model; else what is wrong ("hidden1 is 64, this build
  /// is compiled for 32", "weight 17 is not finite", "caution threshold 0.6 is not below the
  /// guard threshold 0.5", …).
  std::string validate() const;
  /// The network weights in Eigen form; call after validate() succeeded.
  ShippedFallNetwork::Weights networkWeights() const;
};

}  // namespace walker::predict
