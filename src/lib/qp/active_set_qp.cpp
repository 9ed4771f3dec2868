#include "walker/qp/active_set_qp.hpp"

#include <algorithm>

#include "walker/qp/active_set_qp_impl.hpp"

namespace walker::qp {

const char* toString(QpStatus s) noexcept {
  switch (s) {
    case QpStatus::kOptimal:
      return "optimal";
    case QpStatus::kInfeasible:
      return "infeasible";
    case QpStatus::kMaxIterations:
      return "max_iterations";
    case QpStatus::kInvalidInput:
      return "invalid_input";
    case QpStatus::kNotConvex:
      return "not_convex";
  }
  return "unknown";
}

double KktResidual::max() const noexcept {
  return std::max({stationarity, primal, dual, complementarity});
}

template class ActiveSetQp<kWalkerMaxVariables, kWalkerMaxConstraints>;

}  // namespace walker::qp
