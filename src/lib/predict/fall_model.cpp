#include "walker/predict/fall_model.hpp"

#include <cmath>

namespace walker::predict {

namespace {
std::string shapeError(const char* name, int got, int want) {
  return std::string(name) + " is " + std::to_string(got) + ", this build is compiled for " +
         std::to_string(want);
}
}  // namespace

std::string FallAlarmParams::validate() const {
  if (threshold == 0.0) return "threshold missing (0)";
  if (!(threshold > 0.0 && threshold < 1.0))
    return "threshold " + std::to_string(threshold) + " must be in (0, 1)";
  if (!(release_threshold >= 0.0 && release_threshold <= threshold))
    return "release threshold must be in [0, threshold]";
  if (!(debounce_s >= 0.0 && debounce_s <= 10.0)) return "debounce must be in [0, 10] s";
  if (!(release_s >= 0.0 && release_s <= 60.0)) return "release time must be in [0, 60] s";
  return {};
}

std::string FallModel::validate() const {
  if (inputs != kFallInputs) return shapeError("inputs", inputs, kFallInputs);
  if (hidden1 != kFallHidden1) return shapeError("hidden1", hidden1, kFallHidden1);
  if (hidden2 != kFallHidden2) return shapeError("hidden2", hidden2, kFallHidden2);
  if (attention != kFallAttention) return shapeError("attention size", attention, kFallAttention);
  if (window != kFallWindow) return shapeError("attention window", window, kFallWindow);
  if (classes != 2) return shapeError("classes", classes, 2);
  if (conv_channels != kFallConvChannels)
    return shapeError("convolution channels", conv_channels, kFallConvChannels);
  if (conv_kernel != kFallConvKernel)
    return shapeError("convolution kernel", conv_kernel, kFallConvKernel);
  if (members != kFallMembers) return shapeError("ensemble members", members, kFallMembers);
  if (feature_set != FallFeatures::kFeatureSet)
    return shapeError("feature set", feature_set, FallFeatures::kFeatureSet);
  if (!(std::abs(tilt_tau_s - FallFeatures::kTiltTauS) <= 1e-6))
    return "tilt time constant is " + std::to_string(tilt_tau_s) + " s, this build computes " +
           std::to_string(FallFeatures::kTiltTauS) + " s";
  if (!(rate_hz >= 1.0 && rate_hz <= 1000.0)) return "model rate must be in [1, 1000] Hz";
  if (auto e = guard.validate(); !e.empty()) return "guard (FALL_GUARD) operating point: " + e;
  if (auto e = caution.validate(); !e.empty()) return "caution operating point: " + e;
  if (!(caution.threshold < guard.threshold))
    return "caution threshold " + std::to_string(caution.threshold) +
           " is not below the guard threshold " + std::to_string(guard.threshold) +
           ": CAUTION must come before FALL_GUARD";
  for (int i = 0; i < kFallInputs; ++i) {
    if (!std::isfinite(mean[i])) return "input mean " + std::to_string(i) + " is not finite";
    if (!(std::isfinite(std[i]) && std[i] > 0.0))
      return "input std " + std::to_string(i) + " must be finite and > 0";
  }
  if (weights.size() != ShippedFallNetwork::Weights::kCount)
    return "weight block has " + std::to_string(weights.size()) + " values, the network needs " +
           std::to_string(ShippedFallNetwork::Weights::kCount);
  for (std::size_t i = 0; i < weights.size(); ++i)
    if (!std::isfinite(weights[i])) return "weight " + std::to_string(i) + " is not finite";
  return {};
}

ShippedFallNetwork::Weights FallModel::networkWeights() const {
  ShippedFallNetwork::Weights w;
  w.assign(weights);
  return w;
}

}  // namespace walker::predict
