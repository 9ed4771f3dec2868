#include "walker/app/qp_json.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace walker::app {

namespace {

using nlohmann::json;

double number(const json& v, const std::string& where, double null_value) {
  if (v.is_null()) {
    if (std::isnan(null_value)) throw QpJsonError(where + " must be a number, got null");
    return null_value;
  }
  if (!v.is_number()) throw QpJsonError(where + " must be a number, got " + v.type_name());
  return v.get<double>();
}

std::vector<double> vector(const json& j, const char* key, int expected, double null_value) {
  std::vector<double> out;
  if (!j.contains(key)) return out;
  const json& v = j.at(key);
  if (!v.is_array()) throw QpJsonError(std::string(key) + " must be an array");
  if (expected >= 0 && static_cast<int>(v.size()) != expected)
    throw QpJsonError(std::string(key) + " has " + std::to_string(v.size()) +
                      " entries, expected " + std::to_string(expected));
  for (std::size_t i = 0; i < v.size(); ++i)
    out.push_back(number(v[i], std::string(key) + "[" + std::to_string(i) + "]", null_value));
  return out;
}

std::vector<double> matrix(const json& j, const char* key, int cols, int& rows) {
  std::vector<double> out;
  const json& v = j.at(key);
  if (!v.is_array()) throw QpJsonError(std::string(key) + " must be an array of rows");
  rows = static_cast<int>(v.size());
  for (std::size_t r = 0; r < v.size(); ++r) {
    const std::string where = std::string(key) + "[" + std::to_string(r) + "]";
    if (!v[r].is_array()) throw QpJsonError(where + " must be an array");
    if (cols < 0) cols = static_cast<int>(v[r].size());
    if (static_cast<int>(v[r].size()) != cols)
      throw QpJsonError(where + " has " + std::to_string(v[r].size()) + " entries, expected " +
                        std::to_string(cols));
    for (std::size_t c = 0; c < v[r].size(); ++c)
      out.push_back(number(v[r][c], where + "[" + std::to_string(c) + "]", std::nan("")));
  }
  return out;
}

json numbers(const double* v, int n) {
  json a = json::array();
  for (int i = 0; i < n; ++i)
    a.push_back(std::isfinite(v[i]) ? json(v[i]) : json());
  return a;
}

json rows(const double* v, int r, int c) {
  json a = json::array();
  for (int i = 0; i < r; ++i)
    a.push_back(numbers(v + static_cast<std::ptrdiff_t>(i) * c, c));
  return a;
}

}  // namespace

qp::QpView JsonQp::view() const noexcept {
  return {n, m, H.data(), g.data(), lb.data(), ub.data(), A.data(), lbA.data(), ubA.data()};
}

JsonQp qpFromJson(const json& j) {
  if (!j.is_object()) throw QpJsonError("a QP must be a JSON object");
  for (const char* key : {"H", "g"})
    if (!j.contains(key)) throw QpJsonError(std::string("missing \"") + key + "\"");
  JsonQp q;
  int rows_h = 0;
  q.H = matrix(j, "H", -1, rows_h);
  q.n = rows_h;
  if (q.n < 1) throw QpJsonError("H must have at least one row");
  if (static_cast<int>(q.H.size()) != q.n * q.n) throw QpJsonError("H must be square");
  q.g = vector(j, "g", q.n, std::nan(""));
  q.lb = vector(j, "lb", q.n, -qp::kInf);
  q.ub = vector(j, "ub", q.n, qp::kInf);
  if (q.lb.empty()) q.lb.assign(q.n, -qp::kInf);
  if (q.ub.empty()) q.ub.assign(q.n, qp::kInf);
  if (j.contains("A")) {
    q.A = matrix(j, "A", q.n, q.m);
  } else if (j.contains("lbA") || j.contains("ubA")) {
    throw QpJsonError("lbA/ubA given without A");
  }
  q.lbA = vector(j, "lbA", q.m, -qp::kInf);
  q.ubA = vector(j, "ubA", q.m, qp::kInf);
  if (q.lbA.empty()) q.lbA.assign(q.m, -qp::kInf);
  if (q.ubA.empty()) q.ubA.assign(q.m, qp::kInf);
  if (j.contains("working_set")) {
    const json& w = j.at("working_set");
    if (!w.is_array()) throw QpJsonError("working_set must be an array");
    for (std::size_t i = 0; i < w.size(); ++i) {
      const std::string where = "working_set[" + std::to_string(i) + "]";
      if (!w[i].is_array() || w[i].size() != 3 || !w[i][0].is_number_integer() ||
          !w[i][1].is_number_integer() || !w[i][2].is_number())
        throw QpJsonError(where + " must be [index, side, multiplier]");
      const int index = w[i][0].get<int>();
      const int side = w[i][1].get<int>();
      if (index < 0 || index >= q.n + q.m || (side != 1 && side != -1))
        throw QpJsonError(where + ": index must be in [0, n + m) and side ±1");
      q.working_set.push_back({index, static_cast<std::int8_t>(side), w[i][2].get<double>()});
    }
  }
  return q;
}

json parseJson(std::string_view text, const std::string& source) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    // parse_error for the syntax, out_of_range for a number beyond a double ("1e999"): both
    // are the file's fault, and both name the byte where it happened.
    throw QpJsonError(source + ": " + e.what());
  }
}

json loadJsonFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw QpJsonError(path + ": cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return parseJson(s.str(), path);
}

json qpToJson(const qp::QpView& qp, std::span<const qp::ActiveConstraint> working_set) {
  json j;
  j["H"] = rows(qp.H, qp.n, qp.n);
  j["g"] = numbers(qp.g, qp.n);
  j["lb"] = numbers(qp.lb, qp.n);
  j["ub"] = numbers(qp.ub, qp.n);
  if (qp.m > 0) {
    j["A"] = rows(qp.A, qp.m, qp.n);
    j["lbA"] = numbers(qp.lbA, qp.m);
    j["ubA"] = numbers(qp.ubA, qp.m);
  }
  if (!working_set.empty()) {
    json w = json::array();
    for (const auto& e : working_set)
      w.push_back({e.index, static_cast<int>(e.side), e.multiplier});
    j["working_set"] = w;
  }
  return j;
}

json resultToJson(const qp::QpResult& r, const qp::ConstVectorMap& x) {
  json j;
  j["status"] = qp::toString(r.status);
  j["x"] = numbers(x.data(), static_cast<int>(x.size()));
  j["objective"] = std::isfinite(r.objective) ? json(r.objective) : json();
  j["iterations"] = r.iterations;
  j["active_constraints"] = r.active;
  j["kkt_residual"] = {{"stationarity", r.kkt.stationarity},
                       {"primal", r.kkt.primal},
                       {"dual", r.kkt.dual},
                       {"complementarity", r.kkt.complementarity}};
  if (r.offending_index >= 0) j["offending_index"] = r.offending_index;
  return j;
}

}  // namespace walker::app
