#pragma once
// An ensemble of fall networks trained from different seeds (issue 21), run side by side on the
// same normalised input. The calibration is folded into every member's output layer
// (tools/fall/calibration.py, fold_ensemble): member m's log-odds are (a/M)·z_m + b/M, so their
// sum is the calibrated log-odds of the members' mean, a·mean(z) + b, and
//
//   P = σ(Σ_m z'_m) = 1 / (1 + e^{−Σ_m z'_m})
//
// summed in member order in float32, as tools/fall/model.py's FallEnsemble does. One member is
// the single network: P = 1/(1 + e^{z₀ − z₁}) bit for bit. Sizes are template parameters; one
// step allocates nothing.
#include <array>
#include <cmath>
#include <cstddef>
#include <span>
#include <string>

#include "walker/predict/fall_network.hpp"

namespace walker::predict {

template <int M, typename Net>
class FallEnsemble {
  static_assert(M >= 1, "an ensemble has at least one member");

 public:
  static constexpr int kMembers = M;
  using Member = Net;
  using Input = typename Net::Input;

  /// The members' weights, each in the network's own file order, one after the other.
  struct Weights {
    std::array<typename Net::Weights, M> members{};
    static constexpr std::size_t kCount = M * Net::Weights::kCount;

    /// Returns an error message, empty on success.
    std::string assign(std::span<const float> flat) {
      if (flat.size() != kCount)
        return "weight block has " + std::to_string(flat.size()) + " values, the " +
               std::to_string(M) + "-member ensemble needs " + std::to_string(kCount);
      for (std::size_t m = 0; m < static_cast<std::size_t>(M); ++m) {
        auto e = members[m].assign(flat.subspan(m * Net::Weights::kCount, Net::Weights::kCount));
        if (!e.empty()) return "member " + std::to_string(m) + ": " + e;
      }
      return {};
    }
  };

  FallEnsemble() = default;
  explicit FallEnsemble(const Weights& w) {
    for (std::size_t m = 0; m < static_cast<std::size_t>(M); ++m)
      nets_[m] = Net(w.members[m]);
  }

  void reset() noexcept {
    for (auto& n : nets_)
      n.reset();
    p_ = 0.0F;
  }

  /// One model step; returns P(fall imminent) in [0, 1].
  float step(const Input& x) noexcept {
    float z = 0.0F;
    for (auto& n : nets_)
      z += n.stepLogOdds(x);
    // M = 1: e^{−(z₁ − z₀)} = e^{z₀ − z₁} exactly, the single network's expression.
    p_ = 1.0F / (1.0F + std::exp(-z));
    return p_;
  }

  float probability() const noexcept { return p_; }

 private:
  std::array<Net, M> nets_{};
  float p_ = 0.0F;
};

}  // namespace walker::predict
