#pragma once
// Cholesky factorisation and solve of a small symmetric positive definite system held in a
// fixed-capacity array (the PSR local least squares, k ≤ 6; the AR(2) baseline, 3 × 3).
// Written out rather than taken from Eigen so that the real-time path has no hidden temporaries
// and the conditioning test reads the pivots directly. Allocation-free.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

namespace walker::predict {

template <int MaxN>
class SmallCholesky {
 public:
  /// Row-major MaxN × MaxN storage of the matrix to factorise.
  using Matrix = std::array<double, static_cast<std::size_t>(MaxN) * MaxN>;

  /// Position of (row, column) in the row-major MaxN × MaxN storage.
  static constexpr std::size_t at(int row, int column) noexcept {
    return static_cast<std::size_t>(row) * MaxN + static_cast<std::size_t>(column);
  }

  /// Factorises the leading n × n block of `a` (row-major, only the lower triangle is read):
  /// A = L Lᵀ. False when a pivot is not positive and finite.
  bool factorise(const Matrix& a, int n) noexcept {
    n_ = n;
    min_pivot2_ = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j <= i; ++j) {
        double s = a[at(i, j)];
        for (int p = 0; p < j; ++p)
          s -= l_[at(i, p)] * l_[at(j, p)];
        if (i == j) {
          if (!(s > 0.0) || !std::isfinite(s)) return false;
          min_pivot2_ = std::min(min_pivot2_, s);
          l_[at(i, i)] = std::sqrt(s);
        } else {
          l_[at(i, j)] = s / l_[at(j, j)];
        }
      }
    }
    return true;
  }

  /// Smallest squared pivot L_ii²: for a unit-diagonal matrix, a lower bound of the smallest
  /// eigenvalue's order — the conditioning test of the callers.
  double minPivotSquared() const noexcept { return min_pivot2_; }

  /// Solves A x = b in place (b holds x on return).
  void solveInPlace(std::array<double, MaxN>& b) const noexcept {
    for (int i = 0; i < n_; ++i) {  // L y = b
      double s = b[i];
      for (int p = 0; p < i; ++p)
        s -= l_[at(i, p)] * b[p];
      b[i] = s / l_[at(i, i)];
    }
    for (int i = n_ - 1; i >= 0; --i) {  // Lᵀ x = y
      double s = b[i];
      for (int p = i + 1; p < n_; ++p)
        s -= l_[at(p, i)] * b[p];
      b[i] = s / l_[at(i, i)];
    }
  }

 private:
  int n_ = 0;
  double min_pivot2_ = 0.0;
  Matrix l_{};
};

}  // namespace walker::predict
