// qp-solve's QP reader (src/app/qp_json.cpp: parseJson, then qpFromJson) on arbitrary text.
// Checked: any text gives a QP or a QpJsonError with a non-empty message — nothing else escapes
// (nlohmann's type_error, out_of_range, ...); an accepted QP's arrays have the sizes its n and m
// say, its working set indexes exist and keep the values written (no silent narrowing), and
// writing it (qpToJson, what --dump-qp writes) and reading it again gives the same QP.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_check.hpp"
#include "walker/app/qp_json.hpp"

namespace {

using namespace walker::app;

bool same(const std::vector<double>& a, const std::vector<double>& b) {
  return a == b;  // exact: the writer prints doubles to round-trip
}

void checkShape(const JsonQp& q) {
  const auto n = static_cast<std::size_t>(q.n);
  const auto m = static_cast<std::size_t>(q.m);
  FUZZ_CHECK(q.n >= 1 && q.m >= 0);
  FUZZ_CHECK(q.H.size() == n * n && q.g.size() == n && q.lb.size() == n && q.ub.size() == n);
  FUZZ_CHECK(q.A.size() == m * n && q.lbA.size() == m && q.ubA.size() == m);
  for (const auto& w : q.working_set)
    FUZZ_CHECK(w.index >= 0 && w.index < q.n + q.m && (w.side == 1 || w.side == -1));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  JsonQp q;
  nlohmann::json j;
  try {
    j = parseJson(text, "<fuzz>");
    q = qpFromJson(j);
  } catch (const QpJsonError& e) {
    FUZZ_CHECK(e.what()[0] != '\0');
    return 0;
  }
  checkShape(q);
  if (j.contains("working_set")) {
    const nlohmann::json& w = j.at("working_set");
    FUZZ_CHECK(w.size() == q.working_set.size());
    for (std::size_t i = 0; i < w.size(); ++i) {
      FUZZ_CHECK(w[i][0] == q.working_set[i].index);
      FUZZ_CHECK(w[i][1] == static_cast<int>(q.working_set[i].side));
    }
  }
  const JsonQp back = qpFromJson(qpToJson(q.view(), q.working_set));
  FUZZ_CHECK(back.n == q.n && back.m == q.m);
  FUZZ_CHECK(same(back.H, q.H) && same(back.g, q.g) && same(back.A, q.A));
  FUZZ_CHECK(same(back.lb, q.lb) && same(back.ub, q.ub));
  FUZZ_CHECK(same(back.lbA, q.lbA) && same(back.ubA, q.ubA));
  FUZZ_CHECK(back.working_set.size() == q.working_set.size());
  return 0;
}
