#pragma once
// One LSTM layer for the real-time path (paper 000 §1, eq. 1–6; SPEC §4): sizes are template
// parameters, the weights and the state live inside the object, one step allocates nothing.
// float32 throughout, as the training framework computes it (tools/fall/model.py).
#include <Eigen/Core>

namespace walker::predict {

/// Weights of one layer in PyTorch's layout: gate rows stacked in the order i, f, g, o (input,
/// forget, cell candidate, output), each block `H` rows; bias = b_ih + b_hh.
template <int In, int H>
struct LstmWeights {
  Eigen::Matrix<float, 4 * H, In> w_ih = Eigen::Matrix<float, 4 * H, In>::Zero();
  Eigen::Matrix<float, 4 * H, H> w_hh = Eigen::Matrix<float, 4 * H, H>::Zero();
  Eigen::Matrix<float, 4 * H, 1> bias = Eigen::Matrix<float, 4 * H, 1>::Zero();
};

template <int In, int H>
class LstmLayer {
 public:
  static constexpr int kInputs = In;
  static constexpr int kHidden = H;
  using Input = Eigen::Matrix<float, In, 1>;
  using State = Eigen::Matrix<float, H, 1>;

  LstmLayer() = default;
  explicit LstmLayer(const LstmWeights<In, H>& weights) : w_(weights) {}

  /// Zero hidden and cell state (the state at the start of a sequence in training).
  void reset() noexcept {
    h_.setZero();
    c_.setZero();
  }

  /// One time step; returns h_t.
  const State& step(const Input& x) noexcept {
    // The four gate pre-activations w·[h_{t−1}, x_t] + b of eq. 1, 2, 4, 5 in one product each.
    z_.noalias() = w_.bias;
    z_.noalias() += w_.w_ih * x;
    z_.noalias() += w_.w_hh * h_;
    const auto i = z_.template segment<H>(0).array().logistic();      // eq. 2
    const auto f = z_.template segment<H>(H).array().logistic();      // eq. 1
    const auto g = z_.template segment<H>(2 * H).array().tanh();      // eq. 4
    const auto o = z_.template segment<H>(3 * H).array().logistic();  // eq. 5
    c_.array() = f * c_.array() + i * g;                              // eq. 3
    h_.array() = o * c_.array().tanh();                               // eq. 6
    return h_;
  }

  const State& output() const noexcept { return h_; }
  const State& cell() const noexcept { return c_; }
  const LstmWeights<In, H>& weights() const noexcept { return w_; }

 private:
  LstmWeights<In, H> w_;
  Eigen::Matrix<float, 4 * H, 1> z_ = Eigen::Matrix<float, 4 * H, 1>::Zero();
  State h_ = State::Zero();
  State c_ = State::Zero();
};

}  // namespace walker::predict
