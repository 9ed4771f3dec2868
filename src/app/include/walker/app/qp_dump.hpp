#pragma once
// `--dump-qp DIR`: writes every QP the MPC solves as DIR/qp_NNNNNN.json in the qp-solve
// format (with the warm start the solver was given and the controller's result), so any
// closed-loop sequence can be re-solved (`walkerctl qp-solve`) or timed (`walker-bench
// --qp-sequence DIR`). Writing happens inside the control cycle: a dumping run is not
// real-time (the simulator does not care; the daemon must not install it).
#include <string>

#include "walker/control/mpc_controller.hpp"

namespace walker::app {

class QpDumpWriter final : public control::MpcQpObserver {
 public:
  /// Creates `dir` if needed; throws QpJsonError when it cannot.
  explicit QpDumpWriter(std::string dir);
  void onQp(const qp::QpView& problem, std::span<const qp::ActiveConstraint> warm_start,
            const qp::QpResult& result, const qp::ConstVectorMap& solution) override;
  long written() const noexcept { return count_; }

 private:
  std::string dir_;
  long count_ = 0;
};

}  // namespace walker::app
