// walkerctl qp-solve FILE.json: solves one QP in the SPEC §6 JSON format with the walker's
// own active-set solver (the one the MPC runs). Exit codes: 0 optimal; 1 infeasible or
// iteration cap; 2 unreadable/malformed file, invalid data or a non-convex H.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "walker/app/qp_json.hpp"
#include "walker/qp/active_set_qp.hpp"

namespace walker::ctl {

namespace {

struct Options {
  std::string file;
  bool json = false;
  int max_iterations = 1000;
  bool warm = false;
};

int exitCode(qp::QpStatus s) {
  switch (s) {
    case qp::QpStatus::kOptimal:
      return kExitOk;
    case qp::QpStatus::kInfeasible:
    case qp::QpStatus::kMaxIterations:
      return kExitFailure;
    case qp::QpStatus::kInvalidInput:
    case qp::QpStatus::kNotConvex:
      return kExitUsage;
  }
  return kExitFailure;
}

int runCommand(const Options& o) {
  const app::JsonQp q = app::qpFromJson(app::loadJsonFile(o.file));
  if (q.n > qp::kWalkerMaxVariables || q.m > qp::kWalkerMaxConstraints) {
    std::cerr << "walkerctl qp-solve: " << o.file << ": " << q.n << " variables and " << q.m
              << " rows exceed the solver's capacity (" << qp::kWalkerMaxVariables << ", "
              << qp::kWalkerMaxConstraints << ")\n";
    return kExitUsage;
  }
  auto solver = std::make_unique<qp::WalkerQp>();
  qp::QpOptions options;
  options.max_iterations = o.max_iterations;
  options.warm_start = o.warm && !q.working_set.empty();
  if (options.warm_start) solver->setWarmStart(q.working_set);
  const qp::QpResult r = solver->solve(q.view(), options);
  if (o.json) {
    std::cout << app::resultToJson(r, solver->x()).dump(2) << "\n";
  } else {
    std::printf("status %s after %d iterations (%d active constraints)\n", qp::toString(r.status),
                r.iterations, r.active);
    if (r.offending_index >= 0) std::printf("offending constraint %d\n", r.offending_index);
    std::printf("objective %.17g\nx", r.objective);
    for (int i = 0; i < q.n; ++i)
      std::printf(" %.17g", solver->x()[i]);
    std::printf("\nKKT residual: stationarity %.2e, primal %.2e, dual %.2e, complementarity %.2e\n",
                r.kkt.stationarity, r.kkt.primal, r.kkt.dual, r.kkt.complementarity);
  }
  return exitCode(r.status);
}

}  // namespace

void addQpSolveCommand(CLI::App& app, Action& run) {
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "qp-solve", "Solve a QP given as JSON (SPEC §6 format) with the walker's active-set solver");
  cmd->add_option("file", o->file, "QP file: {\"H\":[[..]],\"g\":[..],\"A\":..,\"lb\":..}")
      ->required();
  cmd->add_flag("--json", o->json, "Print the result as JSON");
  cmd->add_option("--max-iterations", o->max_iterations, "Working-set changes allowed")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_flag("--warm", o->warm, "Start from the file's \"working_set\" (as a dump records it)");
  cmd->callback([o, &run] {
    run = [o] {
      try {
        return runCommand(*o);
      } catch (const app::QpJsonError& e) {
        std::cerr << "walkerctl qp-solve: " << e.what() << "\n";
        return kExitUsage;
      }
    };
  });
}

}  // namespace walker::ctl
