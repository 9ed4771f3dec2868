#pragma once
// Scaled dot-product attention over the last W outputs of the second LSTM layer, one step at a
// time (paper 000 eq. 7–10; SPEC §4). The keys and values of the last W steps live in a ring
// buffer of W slots inside the object: a step computes the newest key and value once,
// overwrites the oldest slot, and attends with the newest query over the columns that exist.
#include <cmath>

#include <Eigen/Core>

namespace walker::predict {

/// W_Q, W_K, W_V: D × H each (PyTorch nn.Linear layout, no bias).
template <int H, int D>
struct AttentionWeights {
  Eigen::Matrix<float, D, H> w_q = Eigen::Matrix<float, D, H>::Zero();
  Eigen::Matrix<float, D, H> w_k = Eigen::Matrix<float, D, H>::Zero();
  Eigen::Matrix<float, D, H> w_v = Eigen::Matrix<float, D, H>::Zero();
};

template <int H, int D, int W>
class StreamingAttention {
  static_assert(W >= 1, "the attention window needs at least one step");

 public:
  static constexpr int kWindow = W;
  using Input = Eigen::Matrix<float, H, 1>;
  using Output = Eigen::Matrix<float, D, 1>;

  StreamingAttention() = default;
  explicit StreamingAttention(const AttentionWeights<H, D>& weights) : w_(weights) {}

  void reset() noexcept {
    keys_.setZero();
    values_.setZero();
    next_ = 0;
    filled_ = 0;
  }

  /// Adds step t's layer-2 output h_t and returns Σ softmax(q·k_i/√D)_i v_i over the last
  /// min(t + 1, W) steps, q = W_Q h_t (eq. 7–10).
  const Output& step(const Input& h) noexcept {
    k_.noalias() = w_.w_k * h;  // eq. 8
    keys_.row(next_) = k_.transpose();
    values_.col(next_).noalias() = w_.w_v * h;  // the value projection of eq. 10
    next_ = next_ + 1 == W ? 0 : next_ + 1;
    if (filled_ < W) ++filled_;
    q_.noalias() = w_.w_q * h;  // eq. 7
    // eq. 9 with the 1/√d scaling of eq. 10, over all W slots (fixed size); slots not yet
    // written (the first W − 1 steps of a sequence) are excluded before the softmax.
    scores_.noalias() = keys_ * q_;
    scores_ *= kScale;
    if (filled_ < W) scores_.tail(W - filled_).setConstant(-kHuge);
    const float top = scores_.maxCoeff();
    scores_ = (scores_.array() - top).exp();
    scores_ /= scores_.sum();
    out_.noalias() = values_ * scores_;
    return out_;
  }

  const Output& output() const noexcept { return out_; }
  /// Steps held in the ring buffer (≤ W).
  int filled() const noexcept { return filled_; }
  const AttentionWeights<H, D>& weights() const noexcept { return w_; }

 private:
  // While the ring is filling, slots 0 … filled − 1 hold the steps so far (next_ = filled_):
  // the unwritten ones are exactly the tail.
  static constexpr float kHuge = 1e30F;
  static inline const float kScale = 1.0F / std::sqrt(static_cast<float>(D));

  AttentionWeights<H, D> w_;
  // Keys one per row (W × D), values one per column (D × W): both products of a step are then
  // column-major matrix × vector.
  Eigen::Matrix<float, W, D> keys_ = Eigen::Matrix<float, W, D>::Zero();
  Eigen::Matrix<float, D, W> values_ = Eigen::Matrix<float, D, W>::Zero();
  Eigen::Matrix<float, D, 1> q_ = Eigen::Matrix<float, D, 1>::Zero();
  Eigen::Matrix<float, D, 1> k_ = Eigen::Matrix<float, D, 1>::Zero();
  Eigen::Matrix<float, W, 1> scores_ = Eigen::Matrix<float, W, 1>::Zero();
  Output out_ = Output::Zero();
  int next_ = 0;
  int filled_ = 0;
};

}  // namespace walker::predict
