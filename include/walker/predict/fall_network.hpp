#pragma once
// The fall network of SPEC §4, streaming: [causal convolution (issue 21) →] LSTM 1 → LSTM 2 →
// attention over the last W layer-2 outputs → fully connected → softmax(2) → P(fall imminent).
// Every size is a template parameter (C = 0: no convolutional front end); one step() is one
// model sample and allocates nothing. It equals tools/fall/model.py run over the whole sequence
// (tests/predict/test_fall_vectors.cpp holds it to PyTorch's outputs).
#include <cmath>
#include <cstddef>
#include <span>
#include <string>
#include <type_traits>

#include <Eigen/Core>

#include "walker/predict/causal_conv.hpp"
#include "walker/predict/lstm_layer.hpp"
#include "walker/predict/streaming_attention.hpp"

namespace walker::predict {

/// Layer 1's input: the convolution's channels, or the inputs themselves without one.
template <int In, int C>
inline constexpr int kLayer1Inputs = C > 0 ? C : In;

/// No front end (C = 0): an empty stand-in, so that the network has one shape in the code.
struct NoConvWeights {};

template <int In, int H1, int H2, int D, int W, int C = 0, int K = 0>
struct FallNetworkWeights {
  using ConvWeights =
      std::conditional_t<(C > 0), CausalConvWeights<In, (C > 0 ? C : 1), (K > 0 ? K : 1)>,
                         NoConvWeights>;
  [[no_unique_address]] ConvWeights conv;
  LstmWeights<kLayer1Inputs<In, C>, H1> lstm1;
  LstmWeights<H1, H2> lstm2;
  AttentionWeights<H2, D> attention;
  Eigen::Matrix<float, 2, D> fc_w = Eigen::Matrix<float, 2, D>::Zero();
  Eigen::Vector2f fc_b = Eigen::Vector2f::Zero();

  /// Number of float32 values in the model file's weight block.
  static constexpr std::size_t kCount = (C > 0 ? C * In * K + C : 0) +
                                        4 * H1 * (kLayer1Inputs<In, C> + H1 + 1) +
                                        4 * H2 * (H1 + H2 + 1) + 3 * D * H2 + 2 * D + 2;

  /// Fills the weights from the file's flat block: [conv weight (C × In × K, PyTorch's order),
  /// conv bias;] lstm1 w_ih, w_hh, bias; lstm2 w_ih, w_hh, bias; W_Q, W_K, W_V; fc weight, fc
  /// bias — each row-major (tools/fall/modelfile.py). Returns an error message, empty on
  /// success.
  std::string assign(std::span<const float> flat) {
    if (flat.size() != kCount)
      return "weight block has " + std::to_string(flat.size()) + " values, the network needs " +
             std::to_string(kCount);
    std::size_t at = 0;
    if constexpr (C > 0) {
      for (int c = 0; c < C; ++c)
        for (int i = 0; i < In; ++i)
          for (int k = 0; k < K; ++k)
            conv.taps[static_cast<std::size_t>(k)](c, i) = flat[at++];
    }
    auto take = [&](auto& m) {
      using M = std::remove_reference_t<decltype(m)>;
      using RowMajor = Eigen::Matrix<float, M::RowsAtCompileTime, M::ColsAtCompileTime,
                                     M::ColsAtCompileTime == 1 ? Eigen::ColMajor : Eigen::RowMajor>;
      m = Eigen::Map<const RowMajor>(flat.data() + at);
      at += static_cast<std::size_t>(M::SizeAtCompileTime);
    };
    if constexpr (C > 0) take(conv.bias);
    take(lstm1.w_ih);
    take(lstm1.w_hh);
    take(lstm1.bias);
    take(lstm2.w_ih);
    take(lstm2.w_hh);
    take(lstm2.bias);
    take(attention.w_q);
    take(attention.w_k);
    take(attention.w_v);
    take(fc_w);
    take(fc_b);
    return {};
  }
};

template <int In, int H1, int H2, int D, int W, int C = 0, int K = 0>
class FallNetwork {
 public:
  static constexpr int kInputs = In;
  static constexpr int kHidden1 = H1;
  static constexpr int kHidden2 = H2;
  static constexpr int kAttention = D;
  static constexpr int kWindow = W;
  static constexpr int kConvChannels = C;
  static constexpr int kConvKernel = C > 0 ? K : 0;
  using Weights = FallNetworkWeights<In, H1, H2, D, W, C, K>;
  using Input = Eigen::Matrix<float, In, 1>;

  FallNetwork() = default;
  explicit FallNetwork(const Weights& w)
      : lstm1_(w.lstm1), lstm2_(w.lstm2), attention_(w.attention), fc_w_(w.fc_w), fc_b_(w.fc_b) {
    if constexpr (C > 0) conv_ = Conv(w.conv);
  }

  /// Back to the state at the start of a sequence.
  void reset() noexcept {
    if constexpr (C > 0) conv_.reset();
    lstm1_.reset();
    lstm2_.reset();
    attention_.reset();
    p_ = 0.0F;
  }

  /// One model step on a normalised input; returns the log-odds z₁ − z₀ of a fall (what an
  /// ensemble sums, fall_ensemble.hpp) and keeps P(fall imminent) = σ(z₁ − z₀).
  float stepLogOdds(const Input& x) noexcept {
    const auto& h1 = [&]() -> const auto& {
      if constexpr (C > 0)
        return lstm1_.step(conv_.step(x));
      else
        return lstm1_.step(x);
    }
    ();
    const auto& h2 = lstm2_.step(h1);
    const auto& context = attention_.step(h2);
    logits_.noalias() = fc_w_ * context;
    logits_ += fc_b_;
    // softmax over two classes: P₁ = e^{z₁}/(e^{z₀} + e^{z₁}) = 1/(1 + e^{z₀ − z₁}).
    p_ = 1.0F / (1.0F + std::exp(logits_(0) - logits_(1)));
    return logits_(1) - logits_(0);
  }

  /// One model step on a normalised input; returns P(fall imminent) in [0, 1].
  float step(const Input& x) noexcept {
    stepLogOdds(x);
    return p_;
  }

  float probability() const noexcept { return p_; }

 private:
  using Conv = CausalConv<In, (C > 0 ? C : 1), (K > 0 ? K : 1)>;
  struct NoConv {};
  [[no_unique_address]] std::conditional_t<(C > 0), Conv, NoConv> conv_;
  LstmLayer<kLayer1Inputs<In, C>, H1> lstm1_;
  LstmLayer<H1, H2> lstm2_;
  StreamingAttention<H2, D, W> attention_;
  Eigen::Matrix<float, 2, D> fc_w_ = Eigen::Matrix<float, 2, D>::Zero();
  Eigen::Vector2f fc_b_ = Eigen::Vector2f::Zero();
  Eigen::Vector2f logits_ = Eigen::Vector2f::Zero();
  float p_ = 0.0F;
};

}  // namespace walker::predict
