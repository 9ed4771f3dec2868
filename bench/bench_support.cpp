#include "bench_support.hpp"

#include <algorithm>
#include <chrono>
#include <memory>

#include "controller_harness.hpp"

namespace walker::bench {

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

/// Solves each QP the controller solved once more, warm (from the controller's own warm
/// start) and cold, with solvers of its own, and times both.
class Resolver final : public control::MpcQpObserver {
 public:
  explicit Resolver(LoopTimes& out) : out_(out) {}
  void onQp(const qp::QpView& problem, std::span<const qp::ActiveConstraint> warm_start,
            const qp::QpResult& result, const qp::ConstVectorMap&) override {
    qp::QpOptions o;
    o.max_iterations = 200;
    warm_->setWarmStart(warm_start);
    auto t0 = Clock::now();
    const qp::QpResult w = warm_->solve(problem, o);
    out_.warm.add(since(t0));
    o.warm_start = false;
    t0 = Clock::now();
    const qp::QpResult c = cold_->solve(problem, o);
    out_.cold.add(since(t0));
    out_.n = problem.n;
    out_.m = problem.m;
    warm_iterations += w.iterations;
    cold_iterations += c.iterations;
    out_.max_warm_iterations = std::max(out_.max_warm_iterations, w.iterations);
    out_.max_active = std::max(out_.max_active, result.active);
    active += result.active;
    ++count;
  }
  double warm_iterations = 0.0, cold_iterations = 0.0, active = 0.0;
  long count = 0;

 private:
  LoopTimes& out_;
  std::unique_ptr<qp::WalkerQp> warm_ = std::make_unique<qp::WalkerQp>();
  std::unique_ptr<qp::WalkerQp> cold_ = std::make_unique<qp::WalkerQp>();
};

/// Times each update() of the controller alone; then has the resolver solve the QP that
/// update() built once more (outside the timed window), from the same warm start.
class TimedMpc final : public control::WheelController {
 public:
  TimedMpc(control::MpcController& mpc, Resolver& resolver, LoopTimes& out, double from_s)
      : mpc_(mpc), resolver_(resolver), out_(out), from_s_(from_s) {}
  control::ControllerOutput update(const control::ControllerInput& in) noexcept override {
    const auto t0 = Clock::now();
    const control::ControllerOutput u = mpc_.update(in);
    const double us = since(t0);
    if (in.t_s >= from_s_ && mpc_.diagnostics().solved) {
      out_.update.add(us);
      if (u.status != control::ControlStatus::kOk) ++out_.failures;
      resolver_.onQp(mpc_.lastQp(), mpc_.lastWarmStart(), mpc_.diagnostics().qp,
                     qp::ConstVectorMap(nullptr, 0));
    }
    return u;
  }
  void reset(const Vec4& f) noexcept override { mpc_.reset(f); }
  const char* name() const noexcept override { return "timed-mpc"; }

 private:
  control::MpcController& mpc_;
  Resolver& resolver_;
  LoopTimes& out_;
  double from_s_;
};

}  // namespace

std::vector<std::string> mismatchOverrides() {
  return {"sim.plant.mass_scale=1.2", "sim.plant.cog_offset_scale=2.0",
          "sim.incoordination.enabled=false"};
}

namespace {

app::WalkerConfig configWith(const std::vector<std::string>& overrides) {
  toml::table root;
  for (const auto& o : overrides)
    app::applyOverride(root, o);
  return app::readConfig(root, "<bench>");
}

}  // namespace

MpcRig::MpcRig(const std::vector<std::string>& overrides)
    : config(configWith(overrides)),
      model(config.robot),
      mpc(model, config.mpc, config.limits),
      path(app::makePath(config.path)),
      walker(config.sim) {
  mpc.setPath(path.get());
}

LoopTimes timeClosedLoop(const std::vector<std::string>& overrides, double seconds, double from_s) {
  MpcRig rig(overrides);
  LoopTimes out;
  Resolver resolver(out);
  TimedMpc timed(rig.mpc, resolver, out, from_s);
  test::runController(rig.walker, timed, *rig.path, rig.config.loop.rate_hz, seconds);
  if (resolver.count > 0) {
    out.warm_iterations = resolver.warm_iterations / static_cast<double>(resolver.count);
    out.cold_iterations = resolver.cold_iterations / static_cast<double>(resolver.count);
    out.mean_active = resolver.active / static_cast<double>(resolver.count);
  }
  return out;
}

}  // namespace walker::bench
