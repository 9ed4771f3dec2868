// The QP exchange format (SPEC §6): round trip, null as ±∞, and errors that name the field.
#include "walker/app/qp_json.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <string>

namespace walker::app {
namespace {

std::string errorOf(const std::string& text) {
  try {
    qpFromJson(parseJson(text, "t.json"));
  } catch (const QpJsonError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(QpJson, WrittenProblemsReadBackExactlyWithInfinitiesAsNull) {
  auto p = std::make_unique<qp::WalkerQpProblem>();
  ASSERT_TRUE(p->resize(2, 1));
  p->H() << 2.0, 0.1, 0.1, 3.0;
  p->g() << 0.1 + 0.2, -1.0 / 3.0;  // values without a short decimal form
  p->lb() << -qp::kInf, 0.0;
  p->ub() << 1.0, qp::kInf;
  p->A() << 1.0, -1.0;
  p->lbA() << -qp::kInf;
  p->ubA() << 0.5;
  const std::vector<qp::ActiveConstraint> ws = {{2, -1, 0.25}};
  const nlohmann::json j = qpToJson(p->view(), ws);
  EXPECT_TRUE(j["lb"][0].is_null());
  const JsonQp q = qpFromJson(parseJson(j.dump(), "round trip"));
  ASSERT_EQ(q.n, 2);
  ASSERT_EQ(q.m, 1);
  EXPECT_EQ(q.g[0], 0.1 + 0.2);
  EXPECT_EQ(q.g[1], -1.0 / 3.0);
  EXPECT_EQ(q.lb[0], -qp::kInf);
  EXPECT_EQ(q.ub[1], qp::kInf);
  EXPECT_EQ(q.lbA[0], -qp::kInf);
  EXPECT_EQ(q.H[1], 0.1);
  ASSERT_EQ(q.working_set.size(), 1u);
  EXPECT_EQ(q.working_set[0].index, 2);
  EXPECT_EQ(q.working_set[0].side, -1);
}

TEST(QpJson, AbsentBoundsAndRowsMeanUnconstrained) {
  const JsonQp q = qpFromJson(parseJson(R"({"H": [[1]], "g": [2]})", "t.json"));
  EXPECT_EQ(q.m, 0);
  EXPECT_EQ(q.lb[0], -qp::kInf);
  EXPECT_EQ(q.ub[0], qp::kInf);
}

TEST(QpJson, BadFieldsAreNamed) {
  EXPECT_NE(errorOf(R"({"g": [1]})").find("missing \"H\""), std::string::npos);
  EXPECT_NE(errorOf(R"({"H": [[1, 0], [0]], "g": [1, 1]})").find("H[1] has 1 entries, expected 2"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"H": [[1]], "g": [null]})").find("g[0] must be a number, got null"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"H": [[1]], "g": [1], "A": [[1, 2]]})").find("A[0] has 2 entries"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"H": [[1]], "g": [1], "lbA": [0]})").find("lbA/ubA given without A"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"H": [[1]], "g": [1], "ub": ["x"]})").find("ub[0] must be a number"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"H": [[1]], "g": [0], "working_set": {"a": 1}})")
                .find("working_set must be an array"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"H": [[1]], "g": [0], "working_set": [[5, 1, 0.0]]})")
                .find("working_set[0]: index must be in [0, n + m)"),
            std::string::npos);
}

TEST(QpJson, SyntaxErrorsCarryThePosition) {
  const std::string e = errorOf("{\"H\": [[1]],\n \"g\": [1,, 2]}");
  EXPECT_NE(e.find("t.json: "), std::string::npos) << e;
  EXPECT_NE(e.find("line 2, column 10"), std::string::npos) << e;
}

// Found by tests/fuzz/fuzz_qp_json.cpp (tests/fuzz/corpus/qp_json/crash-number-overflow): a
// number beyond a double is nlohmann's out_of_range, not a parse_error, and escaped qp-solve's
// handler (exit 1 with the bare library message, no file name) instead of being a QpJsonError.
TEST(QpJson, ANumberBeyondADoubleIsAnErrorNamingTheFile) {
  for (const char* text : {R"({"H": [[1e999]], "g": [0]})", R"({"H": [[1]], "g": [-0.33e3333]})"}) {
    const std::string e = errorOf(text);
    EXPECT_NE(e.find("t.json: "), std::string::npos) << e;
    EXPECT_NE(e.find("number overflow"), std::string::npos) << e;
  }
}

}  // namespace
}  // namespace walker::app
