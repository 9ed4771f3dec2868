#include "walker/predict/psr_local_linear.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>

#include "walker/predict/psr_cholesky.hpp"

namespace walker::predict {

const char* toString(PsrMultiStep m) noexcept {
  switch (m) {
    case PsrMultiStep::kDirect:
      return "direct";
    case PsrMultiStep::kIterated:
      return "iterated";
  }
  return "?";
}

const char* toString(PsrStatus s) noexcept {
  switch (s) {
    case PsrStatus::kPredicted:
      return "predicted";
    case PsrStatus::kShortHistory:
      return "short_history";
    case PsrStatus::kIllConditioned:
      return "ill_conditioned";
    case PsrStatus::kNonFinite:
      return "non_finite";
    case PsrStatus::kNoEmbedding:
      return "no_embedding";
  }
  return "?";
}

std::string PsrFitOptions::validate() const {
  std::ostringstream s;
  if (neighbours < 3 || neighbours > kPsrMaxNeighbours) {
    s << "neighbours must be in [3, " << kPsrMaxNeighbours << "], got " << neighbours;
  } else if (!(ridge >= 0.0 && ridge < 1.0)) {
    s << "ridge must be in [0, 1), got " << ridge;
  } else if (!(min_rcond > 0.0 && min_rcond < 1.0)) {
    s << "min_rcond must be in (0, 1), got " << min_rcond;
  }
  return s.str();
}

int minimumHistory(const PsrEmbedding& e, int horizon, int neighbours) noexcept {
  return (e.dimension - 1) * e.delay + horizon + neighbours;
}

namespace {

/// The window plus up to H predicted values after it (the iterated method's future; the
/// direct method never reads past the window).
struct Series {
  std::span<const double> past;
  const std::array<double, kPsrMaxHorizon>* future;  // (*future)[i]: index past.size() + i
  double at(int i) const noexcept {
    const auto n = static_cast<int>(past.size());
    return i < n ? past[static_cast<std::size_t>(i)] : (*future)[static_cast<std::size_t>(i - n)];
  }
};

struct Scale {
  double inv_y = 0.0;  // 1/σ over the window (0 when σ = 0 or not finite)
  double inv_x = 0.0;
};

double inverseDeviation(std::span<const double> s) noexcept {
  double mean = 0.0;
  for (const double v : s)
    mean += v;
  mean /= static_cast<double>(s.size());
  double ss = 0.0;
  for (const double v : s)
    ss += (v - mean) * (v - mean);
  const double sd = std::sqrt(ss / static_cast<double>(s.size()));
  return sd > 0.0 && std::isfinite(sd) ? 1.0 / sd : 0.0;
}

Scale scaleOf(std::span<const double> x, std::span<const double> y) noexcept {
  Scale s;
  s.inv_y = inverseDeviation(y);
  s.inv_x = x.empty() ? 0.0 : inverseDeviation(x);
  return s;
}

/// The K nearest candidates, kept sorted by distance (insertion; K is small).
struct Neighbours {
  std::array<double, kPsrMaxNeighbours> d2{};
  std::array<int, kPsrMaxNeighbours> index{};
  int count = 0;
  int capacity = 0;

  double bound() const noexcept {
    return count < capacity ? std::numeric_limits<double>::infinity() : d2[count - 1];
  }
  void offer(double d, int j) noexcept {
    int i = count < capacity ? count++ : count - 1;
    while (i > 0 && d2[i - 1] > d) {
      d2[i] = d2[i - 1];
      index[i] = index[i - 1];
      --i;
    }
    d2[i] = d;
    index[i] = j;
  }
};

/// The query's coordinates: y and x at offsets 0, τ, …, (k−1)τ back from its newest sample.
struct Query {
  std::array<double, kPsrMaxDimension> y{};
  std::array<double, kPsrMaxDimension> x{};
};

Query queryAt(const Series& y, const Series& x, bool univariate, int newest, int tau,
              int k) noexcept {
  Query q;
  for (int m = 0; m < k; ++m) {
    q.y[m] = y.at(newest - m * tau);
    q.x[m] = univariate ? 0.0 : x.at(newest - m * tau);
  }
  return q;
}

/// Brute-force scan of the candidates j ∈ [first, last] of the window (Euclidean, scaled).
void findNeighbours(std::span<const double> x, std::span<const double> y, const Query& q,
                    const Scale& s, int tau, int k, int first, int last, Neighbours& nb) noexcept {
  const bool univariate = x.empty();
  for (int j = first; j <= last; ++j) {
    const double bound = nb.bound();
    double d = 0.0;
    for (int m = 0; m < k && d < bound; ++m) {
      const auto i = static_cast<std::size_t>(j - m * tau);
      const double dy = (y[i] - q.y[m]) * s.inv_y;
      d += dy * dy;
      if (!univariate) {
        const double dx = (x[i] - q.x[m]) * s.inv_x;
        d += dx * dx;
      }
    }
    if (d < bound) nb.offer(d, j);
  }
}

/// Least squares of successors on the k delay coordinates of one series (eq. 17–18), centred
/// and unit-scaled: ŷ = t̄ + (q − r̄)ᵀ D (D RᵀR D + λI)⁻¹ D Rᵀ(t − t̄), R the centred regressors.
/// The product in front of (t − t̄) does not depend on the target, so it is computed once as
/// the neighbour weights w_i = 1/K + [R D (D RᵀR D + λI)⁻¹ D (q − r̄)]_i (they sum to 1, the
/// rows of R summing to 0): ŷ = Σ w_i t_i for every horizon step, one solve per fit.
class LocalLinearFit {
 public:
  /// False when the regressors are constant or (nearly) collinear.
  bool fit(std::span<const double> s, const Neighbours& nb, int tau, int k,
           const std::array<double, kPsrMaxDimension>& q, const PsrFitOptions& o) noexcept {
    constexpr int kMax = kPsrMaxDimension;
    n_ = nb.count;
    std::array<std::array<double, kMax>, kPsrMaxNeighbours> centred{};
    std::array<double, kMax> mean{};
    for (int i = 0; i < n_; ++i)
      for (int m = 0; m < k; ++m) {
        centred[i][m] = s[static_cast<std::size_t>(nb.index[i] - m * tau)];
        mean[m] += centred[i][m];
      }
    for (int m = 0; m < k; ++m)
      mean[m] /= n_;
    for (int i = 0; i < n_; ++i)
      for (int m = 0; m < k; ++m)
        centred[i][m] -= mean[m];
    // Normal matrix RᵀR (lower triangle), then unit-scaled: D RᵀR D with D = diag(1/√(RᵀR)ₘₘ).
    SmallCholesky<kMax>::Matrix a{};
    for (int r = 0; r < k; ++r)
      for (int c = 0; c <= r; ++c)
        for (int i = 0; i < n_; ++i)
          a[SmallCholesky<kMax>::at(r, c)] += centred[i][r] * centred[i][c];
    std::array<double, kMax> scale{};
    for (int m = 0; m < k; ++m) {
      const double d = a[SmallCholesky<kMax>::at(m, m)];
      if (!(d > 0.0) || !std::isfinite(d)) return false;
      scale[m] = 1.0 / std::sqrt(d);
    }
    for (int r = 0; r < k; ++r)
      for (int c = 0; c <= r; ++c)
        a[SmallCholesky<kMax>::at(r, c)] *= scale[r] * scale[c];
    SmallCholesky<kMax> chol;
    if (!chol.factorise(a, k) || !(chol.minPivotSquared() >= o.min_rcond)) return false;
    if (o.ridge > 0.0) {
      for (int m = 0; m < k; ++m)
        a[SmallCholesky<kMax>::at(m, m)] += o.ridge;
      if (!chol.factorise(a, k)) return false;
    }
    std::array<double, kMax> v{};
    for (int m = 0; m < k; ++m)
      v[m] = (q[m] - mean[m]) * scale[m];
    chol.solveInPlace(v);
    bool finite = true;
    for (int i = 0; i < n_; ++i) {
      double w = 1.0 / n_;
      for (int m = 0; m < k; ++m)
        w += centred[i][m] * v[m] * scale[m];
      weights_[i] = w;
      finite = finite && std::isfinite(w);
    }
    return finite;
  }

  /// ŷ for the targets t_i = target[index_i + offset], limited to the range of the t_i: the
  /// local map interpolates what the neighbours did, it does not extrapolate beyond it.
  double predict(const Series& target, const Neighbours& nb, int offset) const noexcept {
    double y = 0.0;
    double t_min = std::numeric_limits<double>::infinity();
    double t_max = -t_min;
    for (int i = 0; i < n_; ++i) {
      const double t = target.at(nb.index[i] + offset);
      y += weights_[i] * t;
      t_min = std::min(t_min, t);
      t_max = std::max(t_max, t);
    }
    return std::clamp(y, t_min, t_max);
  }

 private:
  int n_ = 0;
  std::array<double, kPsrMaxNeighbours> weights_{};
};

PsrStatus persist(std::span<const double> y, std::span<double> out, PsrStatus why) noexcept {
  std::fill(out.begin(), out.end(), y.empty() ? 0.0 : y.back());
  return why;
}

}  // namespace

PsrStatus predictLocalLinear(std::span<const double> x, std::span<const double> y,
                             const PsrEmbedding& e, const PsrFitOptions& o,
                             std::span<double> out) noexcept {
  const int k = e.dimension;
  const int tau = e.delay;
  const auto horizon = static_cast<int>(out.size());
  const bool univariate = x.empty();
  if (k < 1 || k > kPsrMaxDimension || tau < 1 || horizon > kPsrMaxHorizon ||
      (!univariate && x.size() != y.size()))
    return persist(y, out, PsrStatus::kNoEmbedding);
  const int neighbours = std::clamp(o.neighbours, 3, kPsrMaxNeighbours);
  const auto n = static_cast<int>(y.size());
  // Candidates j ∈ [(k−1)τ, N−1−H]: a whole delay vector behind, all H successors ahead.
  const int first = (k - 1) * tau;
  const int last = n - 1 - horizon;
  if (neighbours < k + 2 || last - first + 1 < neighbours)
    return persist(y, out, PsrStatus::kShortHistory);
  const Scale scale = scaleOf(x, y);
  if (scale.inv_y == 0.0) return persist(y, out, PsrStatus::kIllConditioned);

  std::array<double, kPsrMaxHorizon> y_future{};
  std::array<double, kPsrMaxHorizon> x_future{};
  const Series ys{y, &y_future};
  const Series xs{x, &x_future};
  Neighbours nb;
  nb.capacity = neighbours;
  LocalLinearFit fit;
  if (o.method == PsrMultiStep::kDirect) {
    const Query q = queryAt(ys, xs, univariate, n - 1, tau, k);
    findNeighbours(x, y, q, scale, tau, k, first, last, nb);
    if (!fit.fit(y, nb, tau, k, q.y, o)) return persist(y, out, PsrStatus::kIllConditioned);
    for (int h = 1; h <= horizon; ++h)  // eq. 17 on the h-step successors (direct)
      out[static_cast<std::size_t>(h - 1)] = fit.predict(ys, nb, h);
  } else {
    // Iterated: the one-step maps of y and x applied H times from the predicted states.
    LocalLinearFit fit_x;
    for (int h = 0; h < horizon; ++h) {
      const Query q = queryAt(ys, xs, univariate, n - 1 + h, tau, k);
      nb.count = 0;
      findNeighbours(x, y, q, scale, tau, k, first, last, nb);
      if (!fit.fit(y, nb, tau, k, q.y, o)) return persist(y, out, PsrStatus::kIllConditioned);
      y_future[h] = fit.predict(ys, nb, 1);
      if (!univariate) {
        if (!fit_x.fit(x, nb, tau, k, q.x, o)) return persist(y, out, PsrStatus::kIllConditioned);
        x_future[h] = fit_x.predict(xs, nb, 1);
      }
      out[static_cast<std::size_t>(h)] = y_future[h];
    }
  }

  for (const double v : out)
    if (!std::isfinite(v)) return persist(y, out, PsrStatus::kNonFinite);
  return PsrStatus::kPredicted;
}

}  // namespace walker::predict
