#pragma once
// The real-time PSR predictor of one axis (SPEC §2 step 4, §5): history + local linear
// prediction over the horizon + a per-step blend with persistence weighted by how each has
// actually done lately. Storage is inside the object; push() and predict() allocate nothing,
// lock nothing and never throw.
//
// Blend. The local linear map is only as good as the history's analogues of the present
// state; when the gait changes (a speed incoordination, paper 000 §3.3) the history holds
// none, and its forecasts can be worse than holding the last value. The predictor therefore
// scores its own past forecasts: for every horizon step h it keeps an exponentially weighted
// mean squared error of the PSR forecast (e_h) and of persistence (p_h), measured when the
// sample they forecast arrives, and outputs w_h·PSR + (1−w_h)·persistence with the
// inverse-MSE weight w_h = p_h / (p_h + e_h) (forecast combination, Bates & Granger 1969).
// blend_alpha is the EWMA factor per sample (0.05: a memory of ~20 samples); 0 disables it.
// The forecasts it scores are made by this object, on data it has seen: nothing from the
// future enters (the walk-forward evaluation in psr_evaluation.hpp relies on that).
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "walker/predict/psr_history.hpp"
#include "walker/predict/psr_local_linear.hpp"

namespace walker::predict {

struct PsrOptions {
  PsrFitOptions fit;
  int history_samples = 400;      // 4 s at 100 Hz
  int min_history_samples = 100;  // persistence until the history holds this many (1 s)
  double blend_alpha = 0.05;      // 0: pure PSR, no blend with persistence
  /// Empty when valid, else the first problem, naming the field.
  std::string validate() const;
};

struct PsrAxisResult {
  PsrStatus status = PsrStatus::kNoEmbedding;
  double persistence_weight = 1.0;  // mean of 1 − w_h over the horizon (1: pure persistence)
  bool fellBack() const noexcept { return status != PsrStatus::kPredicted; }
};

template <std::size_t Capacity>
class PsrAxisPredictor {
 public:
  /// `univariate`: predict y from its own delay vectors only (push(y, y) or push(anything, y)).
  explicit PsrAxisPredictor(const PsrOptions& options, bool univariate = false) noexcept
      : options_(options), univariate_(univariate) {
    history_.setLength(static_cast<std::size_t>(std::max(options.history_samples, 1)));
  }

  /// τ and k for the next predictions; false (the old ones stay) when k is outside
  /// [1, kPsrMaxDimension], τ < 1 or the delay vector does not fit in the history.
  bool setEmbedding(const PsrEmbedding& e) noexcept {
    if (e.delay < 1 || e.dimension < 1 || e.dimension > kPsrMaxDimension) return false;
    const auto reach =
        static_cast<std::size_t>(e.dimension - 1) * static_cast<std::size_t>(e.delay);
    if (reach >= history_.length()) return false;
    embedding_ = e;
    has_embedding_ = true;
    return true;
  }
  bool hasEmbedding() const noexcept { return has_embedding_; }
  const PsrEmbedding& embedding() const noexcept { return embedding_; }

  /// Appends one sample (x: companion, y: predicted series); false when it was dropped as
  /// non-finite. Scores the earlier forecasts of this sample for the blend.
  bool push(double x, double y) noexcept {
    if (!history_.push(x, y)) return false;
    ++pushes_;
    if (options_.blend_alpha > 0.0) score(y);
    return true;
  }

  /// Predicts the next out.size() ≤ kPsrMaxHorizon samples of y: out[h−1] is h steps ahead.
  PsrAxisResult predict(std::span<double> out) noexcept {
    PsrAxisResult r;
    const std::span<const double> y = history_.y();
    if (out.size() > static_cast<std::size_t>(kPsrMaxHorizon)) out = out.first(kPsrMaxHorizon);
    Forecast& f = past_[pushes_ % past_.size()];
    f.made_at = pushes_;
    f.steps = static_cast<int>(out.size());
    f.persistence = y.empty() ? 0.0 : y.back();
    const std::span<double> psr(f.psr.data(), out.size());
    const bool warm = y.size() >= static_cast<std::size_t>(options_.min_history_samples);
    r.status = !has_embedding_ ? PsrStatus::kNoEmbedding
               : !warm         ? PsrStatus::kShortHistory
                       : predictLocalLinear(univariate_ ? std::span<const double>{} : history_.x(),
                                            y, embedding_, options_.fit, psr);
    if (r.status != PsrStatus::kPredicted) std::fill(psr.begin(), psr.end(), f.persistence);
    if (options_.blend_alpha <= 0.0 || r.fellBack()) {
      std::copy(psr.begin(), psr.end(), out.begin());
      r.persistence_weight = r.fellBack() ? 1.0 : 0.0;
      return r;
    }
    double persistence_weight = 0.0;
    for (std::size_t h = 0; h < out.size(); ++h) {
      constexpr double kTiny = 1e-300;  // both errors 0 (nothing scored yet): equal weights
      const double w = (err_persist_[h] + kTiny) / (err_persist_[h] + err_psr_[h] + 2.0 * kTiny);
      out[h] = w * psr[h] + (1.0 - w) * f.persistence;
      persistence_weight += 1.0 - w;
    }
    r.persistence_weight = persistence_weight / static_cast<double>(out.size());
    return r;
  }

  std::size_t size() const noexcept { return history_.size(); }
  std::uint64_t dropped() const noexcept { return history_.dropped(); }
  const PsrHistory<Capacity>& history() const noexcept { return history_; }
  /// The blend's running mean squared errors at step h (0-based): PSR and persistence.
  double psrError(std::size_t h) const noexcept { return err_psr_[h]; }
  double persistenceError(std::size_t h) const noexcept { return err_persist_[h]; }

 private:
  struct Forecast {
    std::uint64_t made_at = 0;  // pushes_ when it was made: forecasts pushes made_at + 1 …
    int steps = 0;
    double persistence = 0.0;
    std::array<double, kPsrMaxHorizon> psr{};
  };

  void score(double y) noexcept {
    const double a = options_.blend_alpha;
    for (const Forecast& f : past_) {
      if (f.steps == 0 || f.made_at >= pushes_) continue;
      const std::uint64_t age = pushes_ - f.made_at;
      if (age > static_cast<std::uint64_t>(f.steps)) continue;
      const auto h = static_cast<std::size_t>(age - 1);
      const double e = f.psr[h] - y;
      const double p = f.persistence - y;
      err_psr_[h] += a * (e * e - err_psr_[h]);
      err_persist_[h] += a * (p * p - err_persist_[h]);
    }
  }

  PsrOptions options_;
  bool univariate_;
  PsrHistory<Capacity> history_;
  PsrEmbedding embedding_;
  bool has_embedding_ = false;
  std::uint64_t pushes_ = 0;
  std::array<Forecast, kPsrMaxHorizon + 1> past_{};  // the last H + 1 forecasts, by made_at
  std::array<double, kPsrMaxHorizon> err_psr_{};
  std::array<double, kPsrMaxHorizon> err_persist_{};
};

}  // namespace walker::predict
