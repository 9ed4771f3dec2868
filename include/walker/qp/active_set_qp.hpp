#pragma once
// Hand-rolled dual active-set QP solver for dense, strictly convex problems (SPEC §6).
//
// Method (docs/qp.md says why this one): the dual active-set method of Goldfarb–Idnani in the
// form of DAQP (Arnström, Bemporad, Axehill, IEEE TAC 67(8), 2022). With H = LLᵀ and
// u = Lᵀx + L⁻¹g the QP becomes the least-distance problem
//
//   min ½‖u‖²   s.t.   σᵢ mᵢᵀu ≤ rᵢ,   mᵢ = L⁻¹aᵢ,   rᵢ = σᵢ(bᵢ − aᵢᵀx_u)
//
// (x_u = −H⁻¹g the unconstrained minimiser, σᵢ = +1 for an upper, −1 for a lower side). A
// primal active-set method runs on its dual, max_{λ≥0} −½‖N_Wᵀλ‖² − r_Wᵀλ: every iterate is
// dual feasible, and the primal point u = −N_Wᵀλ becomes feasible only at the optimum. So
// there is no phase 1, any working set with λ ≥ 0 is a valid warm start, and infeasibility
// shows itself as an unbounded dual ray. The working set's Gram matrix N_W N_Wᵀ is kept as
// LDLᵀ and updated when a constraint enters (O(q·n + q²)) or leaves (O(q²) rank-one update),
// never refactored. Bounds are rows eᵢ: their mᵢ = L⁻¹eᵢ starts at entry i, which keeps them
// cheap (most of the MPC's constraints are bounds).
//
// Real-time contract: all storage is inside the object (make it once, off the real-time
// path: at the walker's capacity it is ~0.7 MB, so own it by unique_ptr); solve() allocates
// nothing, throws nothing, and stops after `max_iterations` working-set changes.
#include <cstdint>
#include <span>

#include "walker/qp/qp_problem.hpp"

namespace walker::qp {

enum class QpStatus : std::uint8_t {
  kOptimal = 0,
  kInfeasible = 1,     // no x satisfies the constraints (lb > ub, or a dual ray was found)
  kMaxIterations = 2,  // the iteration cap was reached; x is the least infeasible iterate
  kInvalidInput = 3,   // a size beyond capacity, a NaN/Inf in H, g or A, a NaN bound, H asymmetric
  kNotConvex = 4,      // H is not positive definite (reported, never regularised)
};

const char* toString(QpStatus s) noexcept;

struct QpOptions {
  int max_iterations = 200;        // working-set changes (additions + removals)
  double primal_tolerance = 1e-9;  // constraint violation accepted, × max(1, |bound|)
  double dual_tolerance = 1e-12;   // λ* above −this counts as ≥ 0
  double singular_tolerance = 1e-12;  // a new row is dependent when its LDLᵀ pivot ≤ this·‖n‖²
  double pivot_tolerance = 1e-14;  // Cholesky pivot ≤ this·Hⱼⱼ: not positive definite
  int degenerate_steps = 4;        // zero-length steps in a row before Bland's rule takes over
  bool warm_start = true;          // start from the working set of setWarmStart()/last solve
  bool compute_kkt = true;         // fill QpResult::kkt (costs about one H·x)
};

/// KKT conditions of the result, each as a max-norm: Hx + g + Σ yᵢaᵢ = 0 (stationarity),
/// constraint violation (primal), wrong-signed multipliers (dual), |yᵢ · slackᵢ|
/// (complementarity).
struct KktResidual {
  double stationarity = 0.0;
  double primal = 0.0;
  double dual = 0.0;
  double complementarity = 0.0;
  double max() const noexcept;
};

struct QpResult {
  QpStatus status = QpStatus::kInvalidInput;
  int iterations = 0;
  double objective = 0.0;  // ½xᵀHx + gᵀx at x
  KktResidual kkt;
  int active = 0;            // size of the final working set
  int offending_index = -1;  // for infeasible / invalid_input / not_convex: which entry
  bool bland = false;        // the anti-cycling rule was needed
};

/// One member of a working set: constraint `index` (0..n−1 the bounds of x, n..n+m−1 the rows
/// of A) held at its upper (side = +1) or lower (side = −1) value, with multiplier λ ≥ 0 (free
/// for an equality). The signed multiplier of the KKT conditions is yᵢ = side·λ.
struct ActiveConstraint {
  int index = 0;
  std::int8_t side = 1;
  double multiplier = 0.0;
};

template <int NMax, int MMax>
class ActiveSetQp {
 public:
  static constexpr int kMaxVariables = NMax;
  static constexpr int kMaxConstraints = MMax;

  ActiveSetQp() = default;
  ActiveSetQp(const ActiveSetQp&) = delete;
  ActiveSetQp& operator=(const ActiveSetQp&) = delete;

  /// Solves `qp` (n ≤ NMax, m ≤ MMax). Allocation-free, never throws.
  QpResult solve(const QpView& qp, const QpOptions& options = {}) noexcept;

  /// The solution (or best iterate) of the last solve, n entries.
  ConstVectorMap x() const noexcept { return {x_.data(), n_}; }
  /// Signed multipliers yᵢ of all n + m constraints of the last solve (0 when inactive).
  ConstVectorMap multipliers() const noexcept { return {y_.data(), n_ + m_}; }
  /// The final working set of the last solve.
  std::span<const ActiveConstraint> workingSet() const noexcept {
    return {final_.data(), static_cast<std::size_t>(final_count_)};
  }

  /// The working set (and multipliers) the next solve starts from. After an optimal solve the
  /// solver sets its own final set here; an MPC overrides it with the set shifted by one
  /// stage. Entries beyond NMax, out of range or repeated are ignored by solve().
  void setWarmStart(std::span<const ActiveConstraint> set) noexcept;
  void clearWarmStart() noexcept { warm_count_ = 0; }
  std::span<const ActiveConstraint> warmStart() const noexcept {
    return {warm_.data(), static_cast<std::size_t>(warm_count_)};
  }

 private:
  static constexpr std::size_t kNN = static_cast<std::size_t>(NMax) * NMax;
  static constexpr std::size_t kC = static_cast<std::size_t>(NMax) + MMax;

  // Problem access (bounds are constraints 0..n−1).
  double lower(int i) const noexcept { return i < n_ ? qp_.lb[i] : qp_.lbA[i - n_]; }
  double upper(int i) const noexcept { return i < n_ ? qp_.ub[i] : qp_.ubA[i - n_]; }
  double value(int i, const double* x) const noexcept;  // aᵢᵀx

  QpStatus validate(int& offending) const noexcept;
  bool factorHessian(int& offending) noexcept;
  void forwardL(const double* b, double* y, int first) const noexcept;  // L y = b, b[<first] = 0
  void backwardLt(double* y) const noexcept;                            // Lᵀ y ← y
  // Working set.
  enum class Append : std::uint8_t { kAppended, kDependent };
  void prepareRow(int index, std::int8_t side) noexcept;  // fills row_, row_start_, row_norm2_
  Append tryAppend(int index, std::int8_t side, bool equality, double lambda) noexcept;
  void removeAt(int pos) noexcept;
  void solveGram(const double* rhs, double* out) const noexcept;  // (LDLᵀ)⁻¹ rhs
  void primalFromDual() noexcept;                                 // u, x from λ
  int mostViolated(double& violation, std::int8_t& side, bool bland) noexcept;
  void finish(QpResult& r, const QpOptions& o) noexcept;

  QpView qp_{};
  int n_ = 0;
  int m_ = 0;
  int q_ = 0;  // working-set size
  double primal_tolerance_ = 1e-9;
  double singular_tolerance_ = 1e-12;
  double pivot_tolerance_ = 1e-14;

  std::array<double, kNN> l_{};    // Cholesky factor of H, row-major lower, stride n
  std::array<double, NMax> xu_{};  // unconstrained minimiser
  std::array<double, NMax> x_{};
  std::array<double, NMax> best_x_{};
  std::array<double, NMax> u_{};
  std::array<double, NMax> work_{};
  std::array<double, NMax> work2_{};

  // Working set, position 0..q−1.
  std::array<int, NMax> idx_{};
  std::array<std::int8_t, NMax> side_{};
  std::array<bool, NMax> eq_{};
  std::array<double, NMax> lam_{};
  std::array<double, NMax> lam_star_{};
  std::array<double, NMax> rhs_{};
  std::array<int, NMax> start_{};   // first structurally non-zero entry of the row
  std::array<double, kNN> rows_{};  // nᵢ = σᵢ L⁻¹aᵢ, stride n
  std::array<double, kNN> ld_{};    // unit lower L of LDLᵀ = N_W N_Wᵀ, stride n
  std::array<double, NMax> d_{};
  std::array<std::int8_t, kC> member_{};  // side of constraint i in W, 0 when not in W

  // The candidate row being appended.
  std::array<double, NMax> row_{};
  std::array<double, NMax> gram_col_{};
  int row_start_ = 0;
  double row_norm2_ = 0.0;

  std::array<double, kC> y_{};
  std::array<double, MMax> ax_{};        // A·x of the last check
  std::array<double, MMax> axu_{};       // A·x_u
  std::array<double, MMax> viol_{};      // row violations of the last check
  std::array<double, MMax> row_norm_{};  // ‖aᵢ‖ of the rows, −1 until a check needs it
  std::array<double, NMax> inv_diag_{};  // 1 / Lᵢᵢ
  double last_violation_ = 0.0;
  std::array<ActiveConstraint, NMax> final_{};
  int final_count_ = 0;
  std::array<ActiveConstraint, NMax> warm_{};
  int warm_count_ = 0;
};

}  // namespace walker::qp

namespace walker::qp {

/// The capacity instantiated for the walker (src/lib/qp/active_set_qp.cpp): its MPC with
/// N_c ≤ 40 and N_p ≤ 60 has 4·N_c + 1 variables and 4·N_c + 6·N_p rows; `walkerctl qp-solve`
/// and the benchmarks use the same capacity, so every QP the MPC dumps can be solved again.
inline constexpr int kWalkerMaxVariables = 161;
inline constexpr int kWalkerMaxConstraints = 520;
using WalkerQp = ActiveSetQp<kWalkerMaxVariables, kWalkerMaxConstraints>;
using WalkerQpProblem = QpProblem<kWalkerMaxVariables, kWalkerMaxConstraints>;
extern template class ActiveSetQp<kWalkerMaxVariables, kWalkerMaxConstraints>;

}  // namespace walker::qp
