// The same fall-network step in libtorch (Debian's libtorch-dev 1.13), beside the Eigen one of
// bench_fall.cpp in the same walker-bench run (cmake -DWALKER_WITH_LIBTORCH=ON). One sample at a
// time, inference mode, one thread: what a daemon calling libtorch per IMU sample would pay.
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <cmath>

namespace {

class TorchFallStep {
 public:
  TorchFallStep(int in, int h, int d, int w) : h_(h), d_(d), w_(w) {
    torch::manual_seed(1);
    auto u = [](std::initializer_list<std::int64_t> shape) {
      return torch::rand(shape) * 0.6 - 0.3;
    };
    w_ih1_ = u({4 * h, in});
    w_hh1_ = u({4 * h, h});
    b1_ = u({4 * h});
    w_ih2_ = u({4 * h, h});
    w_hh2_ = u({4 * h, h});
    b2_ = u({4 * h});
    wq_ = u({d, h});
    wk_ = u({d, h});
    wv_ = u({d, h});
    fcw_ = u({2, d});
    fcb_ = u({2});
    zero_b_ = torch::zeros({4 * h});
    h1_ = torch::zeros({1, h});
    c1_ = torch::zeros({1, h});
    h2_ = torch::zeros({1, h});
    c2_ = torch::zeros({1, h});
    keys_ = torch::zeros({w, d});
    values_ = torch::zeros({w, d});
  }

  float step(const torch::Tensor& x) {
    std::tie(h1_, c1_) = torch::lstm_cell(x, {h1_, c1_}, w_ih1_, w_hh1_, b1_, zero_b_);
    std::tie(h2_, c2_) = torch::lstm_cell(h1_, {h2_, c2_}, w_ih2_, w_hh2_, b2_, zero_b_);
    const auto h = h2_[0];
    keys_[next_].copy_(torch::mv(wk_, h));
    values_[next_].copy_(torch::mv(wv_, h));
    next_ = (next_ + 1) % w_;
    filled_ = std::min(filled_ + 1, w_);
    const auto q = torch::mv(wq_, h);
    const auto scores = torch::mv(keys_.narrow(0, 0, filled_), q) / std::sqrt(double(d_));
    const auto context = torch::mv(values_.narrow(0, 0, filled_).t(), torch::softmax(scores, 0));
    const auto logits = torch::mv(fcw_, context) + fcb_;
    return torch::softmax(logits, 0)[1].item<float>();
  }

 private:
  int h_, d_, w_;
  int next_ = 0, filled_ = 0;
  torch::Tensor w_ih1_, w_hh1_, b1_, w_ih2_, w_hh2_, b2_, wq_, wk_, wv_, fcw_, fcb_, zero_b_;
  torch::Tensor h1_, c1_, h2_, c2_, keys_, values_;
};

void BM_TorchFallNetworkStep(benchmark::State& state) {
  torch::set_num_threads(1);
  c10::InferenceMode guard;
  const int h = static_cast<int>(state.range(0));
  TorchFallStep net(10, h, h, 25);  // feature set 1: ten channels
  auto x = torch::full({1, 10}, 0.1F);
  float phase = 0.0F;
  for (auto _ : state) {
    x[0][0] = std::sin(phase += 0.1F);
    benchmark::DoNotOptimize(net.step(x));
  }
}
BENCHMARK(BM_TorchFallNetworkStep)->Arg(32)->Arg(64)->ArgName("hidden");

}  // namespace
