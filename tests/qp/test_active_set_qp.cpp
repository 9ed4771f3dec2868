// The dual active-set QP solver on problems whose answer is known by hand, on every bad input,
// on degenerate and infeasible constraint sets, and without a heap allocation.
#include "walker/qp/active_set_qp.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "alloc_counter.hpp"
#include "walker/util/rng.hpp"

namespace walker::qp {
namespace {

struct Fixture {
  std::unique_ptr<WalkerQpProblem> p = std::make_unique<WalkerQpProblem>();
  std::unique_ptr<WalkerQp> qp = std::make_unique<WalkerQp>();

  /// n variables with H = I, g = −target (so the unconstrained minimiser is `target`),
  /// unbounded, with m zero rows to be filled.
  void identity(const std::vector<double>& target, int m) {
    const int n = static_cast<int>(target.size());
    ASSERT_TRUE(p->resize(n, m));
    p->H().setIdentity();
    for (int i = 0; i < n; ++i)
      p->g()[i] = -target[i];
    p->lb().setConstant(-kInf);
    p->ub().setConstant(kInf);
    p->A().setZero();
    p->lbA().setConstant(-kInf);
    p->ubA().setConstant(kInf);
  }
  QpResult solve(const QpOptions& o = {}) { return qp->solve(p->view(), o); }
};

TEST(ActiveSetQp, UnconstrainedMinimiserIsMinusHInverseG) {
  Fixture f;
  ASSERT_TRUE(f.p->resize(2, 0));
  f.p->H() << 4.0, 1.0, 1.0, 3.0;
  f.p->g() << 1.0, 2.0;
  f.p->lb().setConstant(-kInf);
  f.p->ub().setConstant(kInf);
  const QpResult r = f.solve();
  ASSERT_EQ(r.status, QpStatus::kOptimal);
  // H⁻¹ = [3 −1; −1 4]/11 → x = −H⁻¹g = −[1, 7]/11.
  EXPECT_NEAR(f.qp->x()[0], -1.0 / 11.0, 1e-15);
  EXPECT_NEAR(f.qp->x()[1], -7.0 / 11.0, 1e-15);
  EXPECT_NEAR(r.objective, 0.5 * (1.0 * -1.0 / 11 + 2.0 * -7.0 / 11), 1e-15);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_LT(r.kkt.max(), 1e-14);
}

TEST(ActiveSetQp, ActiveBoundsAndRowsGiveTheProjection) {
  // min ½‖x − (2, 2, 2)‖² with x₀ ≤ 1, x₁ + x₂ ≤ 1, x₂ ≥ 0.75: x = (1, 0.25, 0.75).
  Fixture f;
  f.identity({2.0, 2.0, 2.0}, 1);
  f.p->ub()[0] = 1.0;
  f.p->lb()[2] = 0.75;
  f.p->A() << 0.0, 1.0, 1.0;
  f.p->ubA()[0] = 1.0;
  const QpResult r = f.solve();
  ASSERT_EQ(r.status, QpStatus::kOptimal);
  EXPECT_NEAR(f.qp->x()[0], 1.0, 1e-14);
  EXPECT_NEAR(f.qp->x()[1], 0.25, 1e-14);
  EXPECT_NEAR(f.qp->x()[2], 0.75, 1e-14);
  // Multipliers: y₀ = 1 (upper bound), row y = 1.75, lower bound of x₂: y = −(1.75 − 1.25).
  EXPECT_NEAR(f.qp->multipliers()[0], 1.0, 1e-13);
  EXPECT_NEAR(f.qp->multipliers()[3], 1.75, 1e-13);
  EXPECT_NEAR(f.qp->multipliers()[2], -0.5, 1e-13);
  EXPECT_EQ(r.active, 3);
  EXPECT_LT(r.kkt.max(), 1e-13);
}

TEST(ActiveSetQp, EqualityRowsHoldWithEitherSignOfMultiplier) {
  // x₀ + x₁ = 1 pulls (2, 2) down (y > 0); x₀ − x₁ = 3 with target (0, 0) ... both equalities.
  Fixture f;
  f.identity({2.0, 2.0}, 2);
  f.p->A() << 1.0, 1.0, 1.0, -1.0;
  f.p->lbA() << 1.0, -3.0;
  f.p->ubA() << 1.0, -3.0;
  const QpResult r = f.solve();
  ASSERT_EQ(r.status, QpStatus::kOptimal);
  EXPECT_NEAR(f.qp->x()[0], -1.0, 1e-14);
  EXPECT_NEAR(f.qp->x()[1], 2.0, 1e-14);
  EXPECT_LT(r.kkt.max(), 1e-13);
}

TEST(ActiveSetQp, DuplicatedAndRedundantRowsAreDegenerateButSolved) {
  // The same active row five times, plus a row that is the sum of two others.
  Fixture f;
  f.identity({1.0, 1.0, 1.0}, 8);
  for (int r = 0; r < 5; ++r) {
    f.p->A().row(r) << 1.0, 1.0, 0.0;
    f.p->ubA()[r] = 0.5;
  }
  f.p->A().row(5) << 0.0, 0.0, 1.0;
  f.p->ubA()[5] = 0.0;
  f.p->A().row(6) << 1.0, 1.0, 1.0;
  f.p->ubA()[6] = 0.5;
  f.p->A().row(7) << 2.0, 2.0, 0.0;
  f.p->ubA()[7] = 1.0;
  const QpResult r = f.solve();
  ASSERT_EQ(r.status, QpStatus::kOptimal);
  EXPECT_NEAR(f.qp->x()[0], 0.25, 1e-12);
  EXPECT_NEAR(f.qp->x()[1], 0.25, 1e-12);
  EXPECT_NEAR(f.qp->x()[2], 0.0, 1e-12);
  EXPECT_LE(r.active, 2);  // only independent rows ever enter
  EXPECT_LT(r.kkt.max(), 1e-12);
}

TEST(ActiveSetQp, CrossedBoundsAreInfeasibleNamingTheConstraint) {
  Fixture f;
  f.identity({0.0, 0.0}, 1);
  f.p->lb()[1] = 2.0;
  f.p->ub()[1] = 1.0;
  QpResult r = f.solve();
  EXPECT_EQ(r.status, QpStatus::kInfeasible);
  EXPECT_EQ(r.offending_index, 1);
  f.p->lb()[1] = -kInf;
  f.p->lbA()[0] = 1.0;
  f.p->ubA()[0] = 0.0;
  r = f.solve();
  EXPECT_EQ(r.status, QpStatus::kInfeasible);
  EXPECT_EQ(r.offending_index, 2);
}

TEST(ActiveSetQp, ContradictoryRowsAreInfeasibleNeverOptimal) {
  // x₀ + x₁ ≥ 3 with x ≤ 1: every bound is consistent on its own.
  Fixture f;
  f.identity({0.0, 0.0}, 1);
  f.p->ub().setConstant(1.0);
  f.p->A() << 1.0, 1.0;
  f.p->lbA()[0] = 3.0;
  EXPECT_EQ(f.solve().status, QpStatus::kInfeasible);
  // Two copies of one row with disjoint ranges.
  f.identity({0.0, 0.0}, 2);
  f.p->A() << 1.0, -1.0, -2.0, 2.0;
  f.p->lbA() << 1.0, -kInf;
  f.p->ubA() << kInf, 1.0;  // x₀ − x₁ ≥ 1 and x₀ − x₁ ≥ −0.5 … consistent
  EXPECT_EQ(f.solve().status, QpStatus::kOptimal);
  f.p->ubA()[1] = -4.0;  // −2(x₀ − x₁) ≤ −4 ⇔ x₀ − x₁ ≥ 2: still consistent
  EXPECT_EQ(f.solve().status, QpStatus::kOptimal);
  f.p->lbA()[0] = -kInf;
  f.p->ubA()[0] = 1.0;  // x₀ − x₁ ≤ 1 and ≥ 2: infeasible
  EXPECT_EQ(f.solve().status, QpStatus::kInfeasible);
}

TEST(ActiveSetQp, NonFiniteDataIsInvalidInput) {
  Fixture f;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  f.identity({1.0, 1.0}, 1);
  f.p->H()(1, 0) = f.p->H()(0, 1) = nan;
  EXPECT_EQ(f.solve().status, QpStatus::kInvalidInput);
  f.identity({1.0, 1.0}, 1);
  f.p->g()[1] = kInf;
  EXPECT_EQ(f.solve().status, QpStatus::kInvalidInput);
  f.identity({1.0, 1.0}, 1);
  f.p->A()(0, 1) = -kInf;
  QpResult r = f.solve();
  EXPECT_EQ(r.status, QpStatus::kInvalidInput);
  EXPECT_EQ(r.offending_index, 2);
  f.identity({1.0, 1.0}, 1);
  f.p->lb()[0] = nan;
  EXPECT_EQ(f.solve().status, QpStatus::kInvalidInput);
  f.identity({1.0, 1.0}, 1);
  f.p->lbA()[0] = kInf;  // a x ≥ +∞ is not a constraint anyone meant
  EXPECT_EQ(f.solve().status, QpStatus::kInvalidInput);
  for (int i = 0; i < 2; ++i)
    EXPECT_TRUE(std::isfinite(f.qp->x()[i]));
}

TEST(ActiveSetQp, AsymmetricHessianIsInvalidInput) {
  Fixture f;
  f.identity({1.0, 1.0}, 0);
  f.p->H()(0, 1) = 0.5;
  EXPECT_EQ(f.solve().status, QpStatus::kInvalidInput);
}

TEST(ActiveSetQp, IndefiniteOrSingularHessianIsReportedNotRegularised) {
  Fixture f;
  f.identity({1.0, 1.0}, 0);
  f.p->H() << 1.0, 2.0, 2.0, 1.0;  // eigenvalues 3, −1
  QpResult r = f.solve();
  EXPECT_EQ(r.status, QpStatus::kNotConvex);
  EXPECT_EQ(r.offending_index, 1);
  f.p->H() << 1.0, 1.0, 1.0, 1.0;  // positive semidefinite, singular
  EXPECT_EQ(f.solve().status, QpStatus::kNotConvex);
  f.p->H().setZero();
  EXPECT_EQ(f.solve().status, QpStatus::kNotConvex);
}

TEST(ActiveSetQp, SizesBeyondCapacityAreRefused) {
  Fixture f;
  EXPECT_FALSE(f.p->resize(kWalkerMaxVariables + 1, 0));
  EXPECT_FALSE(f.p->resize(1, kWalkerMaxConstraints + 1));
  f.identity({1.0}, 0);
  QpView v = f.p->view();
  v.n = kWalkerMaxVariables + 1;
  EXPECT_EQ(f.qp->solve(v).status, QpStatus::kInvalidInput);
  v = f.p->view();
  v.m = kWalkerMaxConstraints + 1;
  EXPECT_EQ(f.qp->solve(v).status, QpStatus::kInvalidInput);
}

/// A box-constrained least-distance problem whose every bound is active: it needs n additions.
void boxProblem(Fixture& f, int n) {
  std::vector<double> target(n);
  for (int i = 0; i < n; ++i)
    target[i] = (i % 2 == 0 ? 30.0 : -30.0) * (1.0 + 0.01 * i);
  f.identity(target, 0);
  for (int i = 0; i < n; ++i)
    f.p->H()(i, i) = 1.0 + 0.1 * i;
  f.p->lb().setConstant(-1.0);
  f.p->ub().setConstant(1.0);
}

TEST(ActiveSetQp, IterationCapEndsWithTheLeastInfeasibleIterate) {
  Fixture f;
  boxProblem(f, 20);
  QpOptions o;
  o.max_iterations = 5;
  const QpResult r = f.solve(o);
  EXPECT_EQ(r.status, QpStatus::kMaxIterations);
  EXPECT_EQ(r.iterations, 5);
  EXPECT_GT(r.kkt.primal, 1.0);  // 15 bounds still violated by ≥ 2
  for (int i = 0; i < 20; ++i)
    EXPECT_TRUE(std::isfinite(f.qp->x()[i]));
  o.max_iterations = 20;
  EXPECT_EQ(f.solve(o).status, QpStatus::kOptimal);
}

TEST(ActiveSetQp, WarmStartFromTheOptimalSetNeedsNoIteration) {
  Fixture f;
  boxProblem(f, 30);
  QpOptions cold;
  cold.warm_start = false;
  const QpResult first = f.solve(cold);
  ASSERT_EQ(first.status, QpStatus::kOptimal);
  EXPECT_EQ(first.iterations, 30);
  const QpResult again = f.solve();  // warm from the last optimal set
  ASSERT_EQ(again.status, QpStatus::kOptimal);
  EXPECT_EQ(again.iterations, 0);
  EXPECT_NEAR(again.objective, first.objective, 1e-12 * std::abs(first.objective));
  // A wrong warm start (every bound at the wrong side) still ends at the same optimum.
  std::vector<ActiveConstraint> wrong;
  for (int i = 0; i < 30; ++i)
    wrong.push_back({i, static_cast<std::int8_t>(i % 2 == 0 ? -1 : 1), 1.0});
  f.qp->setWarmStart(wrong);
  const QpResult fixed = f.solve();
  ASSERT_EQ(fixed.status, QpStatus::kOptimal);
  EXPECT_NEAR(fixed.objective, first.objective, 1e-12 * std::abs(first.objective));
  EXPECT_LT(fixed.kkt.max(), 1e-12);
}

/// Random strictly convex QP with a known feasible point (so it is feasible): H = MᵀM + I.
void randomProblem(Fixture& f, util::Rng& rng, int n, int m) {
  ASSERT_TRUE(f.p->resize(n, m));
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      M(i, j) = rng.uniform(-1.0, 1.0);
  f.p->H() = M.transpose() * M + Eigen::MatrixXd::Identity(n, n);
  Eigen::VectorXd x0(n);
  for (int i = 0; i < n; ++i) {
    f.p->g()[i] = rng.uniform(-10.0, 10.0);
    x0[i] = rng.uniform(-1.0, 1.0);
    f.p->lb()[i] = x0[i] - rng.uniform(0.0, 1.0);
    f.p->ub()[i] = x0[i] + rng.uniform(0.0, 1.0);
  }
  for (int r = 0; r < m; ++r) {
    for (int j = 0; j < n; ++j)
      f.p->A()(r, j) = rng.uniform(-1.0, 1.0);
    const double ax = f.p->A().row(r).dot(x0);
    f.p->lbA()[r] = r % 3 == 0 ? -kInf : ax - rng.uniform(0.0, 0.5);
    f.p->ubA()[r] = r % 3 == 1 ? kInf : ax + rng.uniform(0.0, 0.5);
  }
}

TEST(ActiveSetQp, RandomProblemsMeetTheKktConditions) {
  Fixture f;
  util::Rng rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + trial % 41;
    const int m = (trial * 7) % 120;
    randomProblem(f, rng, n, m);
    const QpResult r = f.solve();
    ASSERT_EQ(r.status, QpStatus::kOptimal) << "trial " << trial;
    EXPECT_LT(r.kkt.max(), 1e-8) << "trial " << trial;
  }
}

TEST(ActiveSetQp, ThousandsOfSolvesAllocateNothing) {
  Fixture f;
  util::Rng rng(5);
  randomProblem(f, rng, 41, 220);
  std::uint64_t allocations = 0;
  int optimal = 0;
  QpOptions o;
  o.max_iterations = 2000;  // every tenth solve is cold on a vertex solution: ~200 changes
  {
    test::AllocationCounter counter;
    for (int i = 0; i < 3000; ++i) {
      f.p->g()[i % 41] += 0.01 * ((i % 7) - 3);  // a changing problem, warm started
      if (i % 10 == 0) f.qp->clearWarmStart();
      optimal += f.solve(o).status == QpStatus::kOptimal ? 1 : 0;
    }
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(optimal, 3000);
}

}  // namespace
}  // namespace walker::qp
