#pragma once
// Member definitions of ActiveSetQp. Included by src/lib/qp/active_set_qp.cpp, which
// instantiates the walker's capacity; include it to instantiate another capacity.
#include <algorithm>
#include <cmath>

#include "walker/qp/active_set_qp.hpp"

namespace walker::qp::detail {

/// Inner product with four independent partial sums: the compiler may pair them into SIMD
/// lanes without -ffast-math, and short products (most here are < 41) avoid Eigen's set-up.
inline double dot(const double* a, const double* b, int n) noexcept {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    s0 += a[i] * b[i];
    s1 += a[i + 1] * b[i + 1];
    s2 += a[i + 2] * b[i + 2];
    s3 += a[i + 3] * b[i + 3];
  }
  for (; i < n; ++i)
    s0 += a[i] * b[i];
  return (s0 + s1) + (s2 + s3);
}
/// y += alpha·x (independent lanes: vectorised as it is).
inline void axpy(double alpha, const double* x, double* y, int n) noexcept {
  for (int i = 0; i < n; ++i)
    y[i] += alpha * x[i];
}
/// Steps shorter than this make no progress in the dual: they count towards Bland's rule.
inline constexpr double kZeroStep = 1e-14;

}  // namespace walker::qp::detail

namespace walker::qp {

template <int NMax, int MMax>
void ActiveSetQp<NMax, MMax>::setWarmStart(std::span<const ActiveConstraint> set) noexcept {
  warm_count_ = static_cast<int>(std::min<std::size_t>(set.size(), NMax));
  std::copy_n(set.begin(), warm_count_, warm_.begin());
}

template <int NMax, int MMax>
double ActiveSetQp<NMax, MMax>::value(int i, const double* x) const noexcept {
  if (i < n_) return x[i];
  return detail::dot(qp_.A + static_cast<std::size_t>(i - n_) * n_, x, n_);
}

template <int NMax, int MMax>
QpStatus ActiveSetQp<NMax, MMax>::validate(int& offending) const noexcept {
  offending = -1;
  if (qp_.n < 1 || qp_.n > NMax || qp_.m < 0 || qp_.m > MMax || qp_.H == nullptr ||
      qp_.g == nullptr || qp_.lb == nullptr || qp_.ub == nullptr ||
      (qp_.m > 0 && (qp_.A == nullptr || qp_.lbA == nullptr || qp_.ubA == nullptr)))
    return QpStatus::kInvalidInput;
  // H: finite diagonal, and symmetric (the factorisation reads the lower triangle, so an
  // asymmetric H is a caller's bug); the comparison is written so that NaN or ±∞ off the
  // diagonal fails it too. Non-finite entries of A are found by solve() through A·x_u.
  for (int i = 0; i < n_; ++i) {
    offending = i;
    if (!std::isfinite(qp_.g[i]) || !std::isfinite(qp_.H[i * n_ + i]))
      return QpStatus::kInvalidInput;
    for (int j = 0; j < i; ++j) {
      const double hij = qp_.H[i * n_ + j];
      const double hji = qp_.H[j * n_ + i];
      if (!(std::abs(hij - hji) <= 1e-10 * (std::abs(hij) + std::abs(hji))))
        return QpStatus::kInvalidInput;
    }
  }
  for (int i = 0; i < n_ + m_; ++i) {
    offending = i;
    const double lo = lower(i);
    const double up = upper(i);
    if (std::isnan(lo) || std::isnan(up) || lo == kInf || up == -kInf)
      return QpStatus::kInvalidInput;
  }
  offending = -1;
  for (int i = 0; i < n_ + m_; ++i) {
    if (lower(i) > upper(i)) {
      offending = i;
      return QpStatus::kInfeasible;
    }
  }
  return QpStatus::kOptimal;
}

template <int NMax, int MMax>
bool ActiveSetQp<NMax, MMax>::factorHessian(int& offending) noexcept {
  // Cholesky H = LLᵀ, right-looking: after each pivot the trailing rows are updated by
  // independent contiguous axpys (no division or dot product on the critical path). A pivot
  // at or below pivot_tolerance · Hⱼⱼ (its own diagonal, so that the test does not depend on
  // how the variables are scaled: the MPC's slack has H ≈ 2·10⁹ beside force steps at ≈ 2)
  // means H is not positive definite.
  const std::size_t n = n_;
  for (std::size_t i = 0; i < n; ++i)
    std::copy_n(qp_.H + i * n, i + 1, &l_[i * n]);
  double* col = work2_.data();
  for (std::size_t j = 0; j < n; ++j) {
    const double pivot = l_[j * n + j];
    const double diag = qp_.H[j * n + j];
    if (!(diag > 0.0) || !(pivot > pivot_tolerance_ * diag)) {
      offending = static_cast<int>(j);
      return false;
    }
    const double ljj = std::sqrt(pivot);
    l_[j * n + j] = ljj;
    inv_diag_[j] = 1.0 / ljj;
    for (std::size_t i = j + 1; i < n; ++i)
      col[i] = (l_[i * n + j] *= inv_diag_[j]);
    for (std::size_t i = j + 1; i < n; ++i)
      detail::axpy(-col[i], col + j + 1, &l_[i * n + j + 1], static_cast<int>(i - j));
  }
  return true;
}

template <int NMax, int MMax>
void ActiveSetQp<NMax, MMax>::forwardL(const double* b, double* y, int first) const noexcept {
  // L y = b with b = e_first when `b` is null (a bound's row), else b[i] = 0 for i < first.
  for (int i = 0; i < first; ++i)
    y[i] = 0.0;
  for (int i = first; i < n_; ++i) {
    const double* li = &l_[static_cast<std::size_t>(i) * n_];
    const double bi = b != nullptr ? b[i] : (i == first ? 1.0 : 0.0);
    y[i] = (bi - detail::dot(li + first, y + first, i - first)) * inv_diag_[i];
  }
}

template <int NMax, int MMax>
void ActiveSetQp<NMax, MMax>::backwardLt(double* y) const noexcept {
  // Lᵀ w = y in place, column-oriented so that it reads rows of the row-major L.
  for (int i = n_ - 1; i >= 0; --i) {
    y[i] *= inv_diag_[i];
    detail::axpy(-y[i], &l_[static_cast<std::size_t>(i) * n_], y, i);
  }
}

template <int NMax, int MMax>
void ActiveSetQp<NMax, MMax>::prepareRow(int index, std::int8_t side) noexcept {
  if (index < n_) {
    forwardL(nullptr, row_.data(), index);
    row_start_ = index;
  } else {
    const double* a = qp_.A + static_cast<std::size_t>(index - n_) * n_;
    int first = 0;
    while (first < n_ - 1 && a[first] == 0.0)
      ++first;
    forwardL(a, row_.data(), first);
    row_start_ = first;
  }
  if (side < 0) {
    for (int i = row_start_; i < n_; ++i)
      row_[i] = -row_[i];
  }
  row_norm2_ = detail::dot(row_.data() + row_start_, row_.data() + row_start_, n_ - row_start_);
}

template <int NMax, int MMax>
typename ActiveSetQp<NMax, MMax>::Append ActiveSetQp<NMax, MMax>::tryAppend(
    int index, std::int8_t side, bool equality, double lambda) noexcept {
  // New column of the Gram matrix, c = N_W n_k, then z = L_d⁻¹ c; the new pivot is
  // ‖n_k‖² − zᵀD⁻¹z (bordered LDLᵀ).
  double* z = gram_col_.data();
  for (int p = 0; p < q_; ++p) {
    const int s = std::max(start_[p], row_start_);
    z[p] = detail::dot(&rows_[static_cast<std::size_t>(p) * n_ + s], row_.data() + s, n_ - s);
  }
  double pivot = row_norm2_;
  for (int p = 0; p < q_; ++p) {
    z[p] -= detail::dot(&ld_[static_cast<std::size_t>(p) * n_], z, p);
    pivot -= z[p] * z[p] / d_[p];
  }
  if (!(pivot > singular_tolerance_ * row_norm2_)) return Append::kDependent;
  double* lrow = &ld_[static_cast<std::size_t>(q_) * n_];
  for (int p = 0; p < q_; ++p)
    lrow[p] = z[p] / d_[p];
  d_[q_] = pivot;
  std::copy_n(row_.data(), n_, &rows_[static_cast<std::size_t>(q_) * n_]);
  idx_[q_] = index;
  side_[q_] = side;
  eq_[q_] = equality;
  lam_[q_] = lambda;
  const double bound = side > 0 ? upper(index) : lower(index);
  rhs_[q_] = side * (bound - (index < n_ ? xu_[index] : axu_[index - n_]));
  start_[q_] = row_start_;
  member_[index] = side;
  ++q_;
  return Append::kAppended;
}

template <int NMax, int MMax>
void ActiveSetQp<NMax, MMax>::removeAt(int pos) noexcept {
  // Deleting row/column `pos` of L D Lᵀ leaves the trailing block as L₂₂D₂₂L₂₂ᵀ + d_pos w wᵀ
  // (w = L[pos+1:, pos]); the rank-one update below (Gill, Golub, Murray, Saunders 1974,
  // method C1) restores it in O(q²) instead of refactoring.
  const std::size_t n = n_;
  double* w = work2_.data();
  for (int r = pos + 1; r < q_; ++r)
    w[r] = ld_[r * n + pos];
  double alpha = d_[pos];
  for (int j = pos + 1; j < q_; ++j) {
    const double wj = w[j];
    const double dj = d_[j] + alpha * wj * wj;
    const double beta = alpha * wj / dj;
    alpha *= d_[j] / dj;
    d_[j] = dj;
    for (int r = j + 1; r < q_; ++r) {
      w[r] -= wj * ld_[r * n + j];
      ld_[r * n + j] += beta * w[r];
    }
  }
  member_[idx_[pos]] = 0;
  for (int r = pos + 1; r < q_; ++r) {
    double* dst = &ld_[(r - 1) * n];
    const double* src = &ld_[r * n];
    std::copy_n(src, pos, dst);
    std::copy(src + pos + 1, src + r, dst + pos);
    d_[r - 1] = d_[r];
    std::copy_n(&rows_[r * n], n, &rows_[(r - 1) * n]);
    idx_[r - 1] = idx_[r];
    side_[r - 1] = side_[r];
    eq_[r - 1] = eq_[r];
    lam_[r - 1] = lam_[r];
    rhs_[r - 1] = rhs_[r];
    start_[r - 1] = start_[r];
  }
  --q_;
}

template <int NMax, int MMax>
void ActiveSetQp<NMax, MMax>::solveGram(const double* rhs, double* out) const noexcept {
  for (int p = 0; p < q_; ++p)
    out[p] = rhs[p] - detail::dot(&ld_[static_cast<std::size_t>(p) * n_], out, p);
  for (int p = 0; p < q_; ++p)
    out[p] /= d_[p];
  for (int p = q_ - 1; p > 0; --p)
    detail::axpy(-out[p], &ld_[static_cast<std::size_t>(p) * n_], out, p);
}

template <int NMax, int MMax>
void ActiveSetQp<NMax, MMax>::primalFromDual() noexcept {
  // u = −N_Wᵀλ, x = x_u + L⁻ᵀu (the change of variables u = Lᵀx + L⁻¹g).
  std::fill_n(u_.begin(), n_, 0.0);
  for (int p = 0; p < q_; ++p) {
    const int s = start_[p];
    detail::axpy(-lam_[p], &rows_[static_cast<std::size_t>(p) * n_ + s], u_.data() + s, n_ - s);
  }
  std::copy_n(u_.begin(), n_, work_.begin());
  backwardLt(work_.data());
  for (int i = 0; i < n_; ++i)
    x_[i] = xu_[i] + work_[i];
}

template <int NMax, int MMax>
int ActiveSetQp<NMax, MMax>::mostViolated(double& violation, std::int8_t& side,
                                          bool bland) noexcept {
  // The constraint to add: the largest violation relative to max(1, |bound|), or under
  // Bland's rule the smallest violated index. `violation` returns the largest raw violation
  // over all constraints (the primal infeasibility of this iterate).
  int best = -1;
  double best_score = 0.0;
  violation = 0.0;
  auto consider = [&](int i, double ax) {
    if (member_[i] != 0) return;
    const double lo = lower(i);
    const double up = upper(i);
    const double vu = ax - up;
    const double vl = lo - ax;
    const double v = std::max(vu, vl);
    if (!(v > 0.0)) return;
    violation = std::max(violation, v);
    const double bound = vu >= vl ? up : lo;
    if (v <= primal_tolerance_ * std::max(1.0, std::abs(bound))) return;
    if (best >= 0 && bland) return;
    // Violations are compared as distances to the hyperplanes (÷‖aᵢ‖): on random problems
    // that takes a third fewer working-set changes than raw violations, half as many when
    // rows are badly scaled (docs/qp.md). A norm is computed once, when its row is violated.
    double score = v;
    if (i >= n_) {
      double& norm = row_norm_[i - n_];
      if (norm < 0.0) {
        const double* a = qp_.A + static_cast<std::size_t>(i - n_) * n_;
        norm = std::max(std::sqrt(detail::dot(a, a, n_)), 1e-300);
      }
      score /= norm;
    }
    if (best < 0 || score > best_score) {
      best = i;
      best_score = score;
      side = vu >= vl ? std::int8_t{1} : std::int8_t{-1};
    }
  };
  for (int i = 0; i < n_; ++i)
    consider(i, x_[i]);
  if (m_ > 0) {
    VectorMap ax(ax_.data(), m_);
    if (q_ == 0)
      ax = VectorMap(axu_.data(), m_);  // x = x_u: computed with the validation
    else
      ax.noalias() = qp_.constraints() * ConstVectorMap(x_.data(), n_);
    // One vectorised pass finds the violated rows; only those are looked at closely.
    VectorMap v(viol_.data(), m_);
    v = (ax.array() - ConstVectorMap(qp_.ubA, m_).array())
            .max(ConstVectorMap(qp_.lbA, m_).array() - ax.array());
    for (int r = 0; r < m_; ++r)
      if (viol_[r] > 0.0) consider(n_ + r, ax_[r]);
  }
  return best;
}

template <int NMax, int MMax>
QpResult ActiveSetQp<NMax, MMax>::solve(const QpView& qp, const QpOptions& options) noexcept {
  QpResult r;
  qp_ = qp;
  n_ = std::clamp(qp.n, 0, NMax);
  m_ = std::clamp(qp.m, 0, MMax);
  q_ = 0;
  final_count_ = 0;
  primal_tolerance_ = options.primal_tolerance;
  singular_tolerance_ = options.singular_tolerance;
  pivot_tolerance_ = options.pivot_tolerance;
  std::fill_n(x_.begin(), n_, 0.0);

  r.status = validate(r.offending_index);
  if (r.status == QpStatus::kOptimal && !factorHessian(r.offending_index))
    r.status = QpStatus::kNotConvex;
  if (r.status != QpStatus::kOptimal) {
    std::fill_n(y_.begin(), n_ + m_, 0.0);
    warm_count_ = 0;
    return r;
  }

  // Unconstrained minimiser x_u = −L⁻ᵀL⁻¹g: the dual's starting point λ = 0.
  forwardL(qp_.g, xu_.data(), 0);
  backwardLt(xu_.data());
  for (int i = 0; i < n_; ++i)
    xu_[i] = -xu_[i];
  // A·x_u, which also finds non-finite entries of A for free: ±∞·x or NaN·x can only sum to
  // ±∞ or NaN, never to a finite row value.
  if (m_ > 0) {
    VectorMap(axu_.data(), m_).noalias() = qp_.constraints() * ConstVectorMap(xu_.data(), n_);
    if (!std::isfinite((VectorMap(axu_.data(), m_).array() * 0.0).sum())) {
      for (int row = 0; row < m_; ++row)
        if (!std::isfinite(axu_[row])) {
          r.status = QpStatus::kInvalidInput;
          r.offending_index = n_ + row;
          break;
        }
      std::fill_n(y_.begin(), n_ + m_, 0.0);
      std::fill_n(x_.begin(), n_, 0.0);
      warm_count_ = 0;
      return r;
    }
  }
  std::fill_n(member_.begin(), n_ + m_, std::int8_t{0});
  std::fill_n(row_norm_.begin(), m_, -1.0);

  if (options.warm_start) {
    for (int w = 0; w < warm_count_ && q_ < n_; ++w) {
      const ActiveConstraint& e = warm_[w];
      if (e.index < 0 || e.index >= n_ + m_ || member_[e.index] != 0) continue;
      if ((e.side > 0 && upper(e.index) == kInf) || (e.side < 0 && lower(e.index) == -kInf) ||
          e.side == 0)
        continue;
      const bool equality = lower(e.index) == upper(e.index);
      const double lambda = equality ? e.multiplier : std::max(0.0, e.multiplier);
      if (!std::isfinite(lambda)) continue;
      // A constraint the unconstrained minimiser already satisfies on that side is a poor
      // guess: entering it would only cost a removal later.
      const double at_xu = e.index < n_ ? xu_[e.index] : axu_[e.index - n_];
      if (!equality && (e.side > 0 ? at_xu <= upper(e.index) : at_xu >= lower(e.index))) continue;
      prepareRow(e.index, e.side);
      tryAppend(e.index, e.side, equality, lambda);  // a dependent row is simply left out
    }
  }

  double best_violation = kInf;
  int zero_steps = 0;
  bool bland = false;
  std::copy_n(xu_.begin(), n_, best_x_.begin());
  auto progress = [&](double t) {
    zero_steps = t <= detail::kZeroStep ? zero_steps + 1 : 0;
    if (zero_steps >= options.degenerate_steps) bland = true;
  };
  // Ratio test of the dual: the first multiplier to reach zero along λ + t·dir. Ties go to
  // the smallest constraint index (Bland), so a degenerate sequence cannot repeat itself.
  auto blocking = [&](const double* dir, double& t_min) {
    int block = -1;
    t_min = kInf;
    double dir_scale = 0.0;
    for (int p = 0; p < q_; ++p)
      dir_scale = std::max(dir_scale, std::abs(dir[p]));
    for (int p = 0; p < q_; ++p) {
      if (eq_[p] || !(dir[p] < -1e-12 * dir_scale)) continue;
      const double t = std::max(0.0, lam_[p]) / -dir[p];
      if (t < t_min || (t == t_min && block >= 0 && idx_[p] < idx_[block])) {
        t_min = t;
        block = p;
      }
    }
    return block;
  };

  r.status = QpStatus::kMaxIterations;
  bool done = false;
  // The cap is checked before each working-set change, so a solve that needs exactly
  // max_iterations changes still ends optimal.
  while (!done) {
    // Full dual step for the working set: λ* = −(N_W N_Wᵀ)⁻¹ r_W.
    solveGram(rhs_.data(), lam_star_.data());
    for (int p = 0; p < q_; ++p)
      lam_star_[p] = -lam_star_[p];
    bool dual_feasible = true;
    for (int p = 0; p < q_; ++p) {
      work2_[p] = lam_star_[p] - lam_[p];
      if (!eq_[p] && lam_star_[p] < -options.dual_tolerance) dual_feasible = false;
    }
    if (!dual_feasible) {
      double t = 0.0;
      const int block = blocking(work2_.data(), t);
      if (block >= 0) {
        if (r.iterations >= options.max_iterations) break;
        t = std::min(t, 1.0);
        for (int p = 0; p < q_; ++p)
          lam_[p] += t * work2_[p];
        lam_[block] = 0.0;
        progress(t);
        removeAt(block);
        ++r.iterations;
        continue;
      }
    }
    for (int p = 0; p < q_; ++p)
      lam_[p] = eq_[p] ? lam_star_[p] : std::max(lam_star_[p], 0.0);
    primalFromDual();
    double violation = 0.0;
    std::int8_t side = 1;
    const int k = mostViolated(violation, side, bland);
    last_violation_ = violation;
    if (violation < best_violation) {
      best_violation = violation;
      std::copy_n(x_.begin(), n_, best_x_.begin());
    }
    if (k < 0) {
      r.status = QpStatus::kOptimal;
      break;
    }
    if (r.iterations >= options.max_iterations) break;
    ++r.iterations;
    const bool equality = lower(k) == upper(k);
    double lambda_k = 0.0;
    prepareRow(k, side);
    while (tryAppend(k, side, equality, lambda_k) == Append::kDependent) {
      // n_k lies in the span of the working set: move along the dual ray (p_W, 1) with
      // N_Wᵀp_W = −n_k. The primal point stays; the dual objective grows linearly, so a ray
      // without a blocking multiplier proves the constraints infeasible.
      double* dir = work2_.data();
      for (int p = 0; p < q_; ++p)
        dir[p] = gram_col_[p] / d_[p];
      for (int p = q_ - 1; p > 0; --p)
        detail::axpy(-dir[p], &ld_[static_cast<std::size_t>(p) * n_], dir, p);
      for (int p = 0; p < q_; ++p)
        dir[p] = -dir[p];
      double t = 0.0;
      const int block = blocking(dir, t);
      if (block < 0) {
        r.status = QpStatus::kInfeasible;
        r.offending_index = k;
        done = true;
        break;
      }
      for (int p = 0; p < q_; ++p)
        lam_[p] += t * dir[p];
      lam_[block] = 0.0;
      lambda_k += t;
      progress(t);
      removeAt(block);
      if (++r.iterations >= options.max_iterations) {
        done = true;
        break;
      }
    }
  }
  if (r.status == QpStatus::kMaxIterations) std::copy_n(best_x_.begin(), n_, x_.begin());
  r.bland = bland;
  finish(r, options);
  return r;
}

template <int NMax, int MMax>
void ActiveSetQp<NMax, MMax>::finish(QpResult& r, const QpOptions& o) noexcept {
  std::fill_n(y_.begin(), n_ + m_, 0.0);
  for (int p = 0; p < q_; ++p) {
    y_[idx_[p]] = side_[p] * lam_[p];
    final_[p] = {idx_[p], side_[p], lam_[p]};
  }
  final_count_ = q_;
  r.active = q_;
  // Hx, reused for the objective and the stationarity residual.
  double* hx = work_.data();
  for (int i = 0; i < n_; ++i)
    hx[i] = detail::dot(qp_.H + static_cast<std::size_t>(i) * n_, x_.data(), n_);
  r.objective = 0.5 * detail::dot(hx, x_.data(), n_) + detail::dot(qp_.g, x_.data(), n_);
  if (o.compute_kkt) {
    KktResidual& k = r.kkt;
    k = {};
    for (int i = 0; i < n_; ++i)
      hx[i] += qp_.g[i] + y_[i];
    for (int row = 0; row < m_; ++row)
      if (y_[n_ + row] != 0.0)
        detail::axpy(y_[n_ + row], qp_.A + static_cast<std::size_t>(row) * n_, hx, n_);
    for (int i = 0; i < n_; ++i)
      k.stationarity = std::max(k.stationarity, std::abs(hx[i]));
    // Constraints outside W were measured by the last check at this very x (optimal); an
    // iterate-capped solve returns another x and is measured afresh.
    if (r.status == QpStatus::kOptimal) {
      k.primal = last_violation_;
    } else {
      for (int i = 0; i < n_ + m_; ++i) {
        const double ax = value(i, x_.data());
        k.primal = std::max({k.primal, ax - upper(i), lower(i) - ax});
      }
    }
    for (int p = 0; p < q_; ++p) {
      const int i = idx_[p];
      const double ax = value(i, x_.data());
      k.primal = std::max({k.primal, ax - upper(i), lower(i) - ax});
      const double slack = side_[p] > 0 ? upper(i) - ax : ax - lower(i);
      k.complementarity = std::max(k.complementarity, std::abs(lam_[p] * slack));
    }
    for (int p = 0; p < q_; ++p)
      if (!eq_[p]) k.dual = std::max(k.dual, -lam_[p]);
  }
  if (r.status == QpStatus::kOptimal) {
    setWarmStart(workingSet());
  } else {
    warm_count_ = 0;
  }
}

}  // namespace walker::qp
