// walkerd: the controller daemon of the walker (SPEC §10; docs/daemon.md).
//
//   walkerd --config FILE [--set KEY=VALUE]... [--sim [--fast]] [--duration S]
//           [--control-socket PATH] [--telemetry FILE]
#include <CLI/CLI.hpp>

#include "daemon.hpp"

int main(int argc, char** argv) {
  CLI::App app{"walkerd - the real-time controller of the walking-rehabilitation robot"};
  walker::daemon::DaemonOptions o;
  app.set_version_flag("--version", std::string("walkerd ") + WALKERD_VERSION);
  app.add_option("--config", o.config, "configuration file")->capture_default_str();
  app.add_option("--set", o.overrides, "override a key: --set loop.rate_hz=400.0 (TOML value)");
  app.add_flag("--sim", o.sim, "run on the in-process simulated walker instead of [hal]'s devices");
  app.add_flag("--fast", o.fast, "--sim only: as fast as the CPU allows, not in real time");
  app.add_option("--duration", o.duration_s, "stop the walker and exit after S seconds")
      ->check(CLI::PositiveNumber);
  app.add_option("--control-socket", o.control_socket,
                 "control socket path (overrides daemon.control_socket; \"\" = none)");
  app.add_option("--telemetry", o.telemetry_file,
                 "per-cycle telemetry file (overrides daemon.telemetry_file; .csv or binary)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return walker::daemon::runDaemon(o);
}
