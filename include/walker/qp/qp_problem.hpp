#pragma once
// A dense convex QP in the form every walker tool speaks (SPEC §6):
//
//   min ½ xᵀHx + gᵀx   s.t.   lb ≤ x ≤ ub,   lbA ≤ A x ≤ ubA
//
// with ±∞ allowed in the bounds and lbA = ubA for an equality row. `QpProblem<NMax, MMax>` owns
// fixed-capacity storage (no heap, ever); its matrices are row-major and dense for the current
// (n, m), seen through Eigen maps. `QpView` is a read-only view of any problem, whatever its
// capacity: the solver and the JSON writer read views.
#include <array>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

namespace walker::qp {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatrixMap = Eigen::Map<RowMajorMatrix>;
using ConstMatrixMap = Eigen::Map<const RowMajorMatrix>;
using VectorMap = Eigen::Map<Eigen::VectorXd>;
using ConstVectorMap = Eigen::Map<const Eigen::VectorXd>;

/// Read-only view: H is n×n, A is m×n, both row-major and dense (row stride n).
struct QpView {
  int n = 0;
  int m = 0;
  const double* H = nullptr;
  const double* g = nullptr;
  const double* lb = nullptr;
  const double* ub = nullptr;
  const double* A = nullptr;
  const double* lbA = nullptr;
  const double* ubA = nullptr;

  ConstMatrixMap hessian() const noexcept { return {H, n, n}; }
  ConstVectorMap gradient() const noexcept { return {g, n}; }
  ConstMatrixMap constraints() const noexcept { return {A, m, n}; }
};

template <int NMax, int MMax>
class QpProblem {
 public:
  static_assert(NMax > 0 && MMax >= 0);
  static constexpr int kMaxVariables = NMax;
  static constexpr int kMaxConstraints = MMax;

  /// Sets the sizes; false (and nothing changed) when they exceed the capacity. The contents
  /// are not cleared: the caller writes every entry of the new sizes.
  bool resize(int n, int m) noexcept {
    if (n < 1 || n > NMax || m < 0 || m > MMax) return false;
    n_ = n;
    m_ = m;
    return true;
  }
  int n() const noexcept { return n_; }
  int m() const noexcept { return m_; }

  MatrixMap H() noexcept { return {h_.data(), n_, n_}; }
  VectorMap g() noexcept { return {g_.data(), n_}; }
  VectorMap lb() noexcept { return {lb_.data(), n_}; }
  VectorMap ub() noexcept { return {ub_.data(), n_}; }
  MatrixMap A() noexcept { return {a_.data(), m_, n_}; }
  VectorMap lbA() noexcept { return {lba_.data(), m_}; }
  VectorMap ubA() noexcept { return {uba_.data(), m_}; }

  QpView view() const noexcept {
    return {n_,         m_,        h_.data(),   g_.data(),  lb_.data(),
            ub_.data(), a_.data(), lba_.data(), uba_.data()};
  }

 private:
  int n_ = 0;
  int m_ = 0;
  std::array<double, static_cast<std::size_t>(NMax) * NMax> h_{};
  std::array<double, NMax> g_{};
  std::array<double, NMax> lb_{};
  std::array<double, NMax> ub_{};
  std::array<double, static_cast<std::size_t>(MMax) * NMax> a_{};
  std::array<double, MMax> lba_{};
  std::array<double, MMax> uba_{};
};

}  // namespace walker::qp
