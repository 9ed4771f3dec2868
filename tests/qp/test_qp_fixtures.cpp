// The solver against an independent one: ≥ 500 QPs solved by CVXOPT (tools/gen_qp_fixtures.py,
// committed in tests/data/qp/random_qps.jsonl), including degenerate and infeasible ones.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include "walker/app/qp_json.hpp"
#include "walker/qp/active_set_qp.hpp"

namespace walker::qp {
namespace {

const std::string kFixtures = std::string(WALKER_SOURCE_DIR) + "/tests/data/qp/random_qps.jsonl";

TEST(QpFixtures, AgreesWithCvxoptOnXObjectiveAndInfeasibility) {
  std::ifstream in(kFixtures);
  ASSERT_TRUE(in) << kFixtures;
  auto solver = std::make_unique<WalkerQp>();
  QpOptions options;
  options.warm_start = false;
  options.max_iterations = 2000;
  int problems = 0, infeasible = 0, largest_n = 0, largest_m = 0, degenerate = 0;
  double worst_x = 0.0, worst_objective = 0.0, worst_kkt = 0.0;
  std::string line;
  while (std::getline(in, line)) {
    const nlohmann::json j = app::parseJson(line, kFixtures);
    const app::JsonQp q = app::qpFromJson(j);
    const nlohmann::json& expected = j.at("expected");
    const std::string name = j.at("name").get<std::string>();
    const QpResult r = solver->solve(q.view(), options);
    ++problems;
    largest_n = std::max(largest_n, q.n);
    largest_m = std::max(largest_m, q.m);
    degenerate += r.bland ? 1 : 0;
    if (expected.at("status") == "infeasible") {
      ++infeasible;
      EXPECT_EQ(r.status, QpStatus::kInfeasible) << name;
      continue;
    }
    ASSERT_EQ(r.status, QpStatus::kOptimal) << name;
    const auto& xr = expected.at("x");
    double x_scale = 1.0;
    for (const auto& v : xr)
      x_scale = std::max(x_scale, std::abs(v.get<double>()));
    double dx = 0.0;
    for (int i = 0; i < q.n; ++i)
      dx = std::max(dx, std::abs(solver->x()[i] - xr[i].get<double>()));
    const double f = expected.at("objective").get<double>();
    const double df = std::abs(r.objective - f) / std::max(1.0, std::abs(f));
    EXPECT_LE(dx, 1e-6 * x_scale) << name;
    EXPECT_LE(df, 1e-8) << name;
    worst_x = std::max(worst_x, dx / x_scale);
    worst_objective = std::max(worst_objective, df);
    worst_kkt = std::max(worst_kkt, r.kkt.max());
  }
  EXPECT_GE(problems, 500);
  EXPECT_GE(infeasible, 50);
  EXPECT_EQ(largest_n, 41);
  std::printf(
      "%d QPs (%d infeasible), up to n = %d, m = %d: max |x - x_cvxopt| %.2e (relative to "
      "max(1, |x|)), max objective error %.2e relative, max KKT residual %.2e, Bland's rule "
      "in %d\n",
      problems, infeasible, largest_n, largest_m, worst_x, worst_objective, worst_kkt, degenerate);
  RecordProperty("worst_x", std::to_string(worst_x));
  RecordProperty("worst_objective", std::to_string(worst_objective));
}

}  // namespace
}  // namespace walker::qp
