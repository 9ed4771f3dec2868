#pragma once
// The fall network's convolutional front end (issue 21): a causal 1-D convolution over the last
// K model steps' normalised inputs, then ReLU, streaming one step at a time. It is
// torch.nn.Conv1d(In, C, K) on the sequence padded with K − 1 zero steps on the left
// (tools/fall/model.py): before a sequence has K steps the missing ones are zero — the training
// mean, since the inputs are normalised — exactly what the ring holds after reset().
//
//   y_t = ReLU(b + Σ_{k=0}^{K−1} W_k x_{t−K+1+k})
//
// Sizes are template parameters, the weights and the ring live inside the object; one step
// allocates nothing.
#include <array>

#include <Eigen/Core>

namespace walker::predict {

/// Weights in PyTorch's Conv1d layout: weight[c][i][k] (out channel, in channel, tap; tap K − 1
/// multiplies the newest step), stored here as one C × In matrix per tap.
template <int In, int C, int K>
struct CausalConvWeights {
  std::array<Eigen::Matrix<float, C, In>, K> taps = [] {
    std::array<Eigen::Matrix<float, C, In>, K> t;
    for (auto& m : t)
      m.setZero();
    return t;
  }();
  Eigen::Matrix<float, C, 1> bias = Eigen::Matrix<float, C, 1>::Zero();
};

template <int In, int C, int K>
class CausalConv {
  static_assert(In > 0 && C > 0 && K > 0, "a convolution needs inputs, channels and taps");

 public:
  using Input = Eigen::Matrix<float, In, 1>;
  using Output = Eigen::Matrix<float, C, 1>;

  CausalConv() { reset(); }
  explicit CausalConv(const CausalConvWeights<In, C, K>& w) : w_(w) { reset(); }

  /// The K − 1 steps before a sequence's first are zero (the left padding of training).
  void reset() noexcept {
    for (auto& x : ring_)
      x.setZero();
    newest_ = 0;
  }

  const Output& step(const Input& x) noexcept {
    newest_ = (newest_ + 1) % K;
    ring_[static_cast<std::size_t>(newest_)] = x;
    y_ = w_.bias;
    // Tap k multiplies x_{t−K+1+k}: the oldest step in the ring is the one after the newest.
    for (int k = 0; k < K; ++k) {
      const auto slot = static_cast<std::size_t>((newest_ + 1 + k) % K);
      y_.noalias() += w_.taps[static_cast<std::size_t>(k)] * ring_[slot];
    }
    y_ = y_.cwiseMax(0.0F);  // ReLU
    return y_;
  }

 private:
  CausalConvWeights<In, C, K> w_;
  std::array<Input, K> ring_{};
  int newest_ = 0;
  Output y_ = Output::Zero();
};

}  // namespace walker::predict
