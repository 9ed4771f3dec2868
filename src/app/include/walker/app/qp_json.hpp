#pragma once
// The QP exchange format of SPEC §6, read by `walkerctl qp-solve`, written by `--dump-qp`:
//
//   {"H":[[..]],"g":[..],"A":[[..]],"lbA":[..],"ubA":[..],"lb":[..],"ub":[..]}
//
// null = −∞ in lb/lbA and +∞ in ub/ubA; A, lbA, ubA, lb, ub may be absent (no rows, unbounded).
// An optional "working_set": [[index, side, multiplier], ...] is the warm start the writer's
// solver started from (side +1 upper, −1 lower), so a replay can start where it started.
// Results are {"status":..,"x":[..],"objective":..,"iterations":..} plus the KKT residual.
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "walker/qp/active_set_qp.hpp"

namespace walker::app {

class QpJsonError : public std::runtime_error {
 public:
  explicit QpJsonError(const std::string& what) : std::runtime_error(what) {}
};

/// A QP read from JSON, owning its data (row-major), viewable by the solver.
struct JsonQp {
  int n = 0;
  int m = 0;
  std::vector<double> H, g, A, lbA, ubA, lb, ub;
  std::vector<qp::ActiveConstraint> working_set;
  qp::QpView view() const noexcept;
};

/// Throws QpJsonError naming the field ("A[3] has 4 entries, expected 41").
JsonQp qpFromJson(const nlohmann::json& j);
/// Parses text; a syntax error is a QpJsonError carrying nlohmann's message with its position.
nlohmann::json parseJson(std::string_view text, const std::string& source);
/// Reads and parses a file (a missing file is a QpJsonError naming the path).
nlohmann::json loadJsonFile(const std::string& path);

nlohmann::json qpToJson(const qp::QpView& qp,
                        std::span<const qp::ActiveConstraint> working_set = {});
nlohmann::json resultToJson(const qp::QpResult& r, const qp::ConstVectorMap& x);

}  // namespace walker::app
