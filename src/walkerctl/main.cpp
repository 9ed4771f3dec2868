// walkerctl: diagnostics and tools for walkerd (SPEC §1 user (c)).
#include <exception>
#include <iostream>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"walkerctl — diagnostics and tools for the walkerd walker controller"};
  app.require_subcommand(1);
  walker::ctl::Action run;
  walker::ctl::addGlobalOptions(app);
  walker::ctl::addScenarioCommand(app, run);
  walker::ctl::addQpSolveCommand(app, run);
  walker::ctl::addPsrCommand(app, run);
  walker::ctl::addEvalFallCommand(app, run);
  walker::ctl::addHalCheckCommand(app, run);
  walker::ctl::addCanFrameCommand(app, run);
  walker::ctl::addDaemonCommands(app, run);
  walker::ctl::addTelemetryCommand(app, run);
  walker::ctl::addReportCommand(app, run);
  walker::ctl::addConfigCommand(app, run);
  walker::ctl::addUdpKeyCommand(app, run);
  try {
    app.parse(argc, argv);
    walker::ctl::applyGlobalOptions(app);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? walker::ctl::kExitOk : walker::ctl::kExitUsage;
  }
  try {
    return run ? run() : walker::ctl::kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "walkerctl: " << e.what() << "\n";
    return walker::ctl::kExitFailure;
  }
}
