#pragma once
// walkerctl sub-commands: each file registers one with CLI11 and sets `run` to its action
// when selected. Exit codes: 0 success, 1 runtime failure, 2 bad usage, input or configuration.
#include <functional>

#include <CLI/CLI.hpp>

namespace walker::ctl {

using Action = std::function<int()>;

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

void addScenarioCommand(CLI::App& app, Action& run);
void addQpSolveCommand(CLI::App& app, Action& run);
void addPsrCommand(CLI::App& app, Action& run);
void addEvalFallCommand(CLI::App& app, Action& run);
void addHalCheckCommand(CLI::App& app, Action& run);
void addCanFrameCommand(CLI::App& app, Action& run);
/// status, monitor, mode, arm, disarm, reset-fault, ping, telemetry, request: walkerd's
/// control socket (daemon_commands.cpp).
void addDaemonCommands(CLI::App& app, Action& run);
void addTelemetryCommand(CLI::App& app, Action& run);
void addConfigCommand(CLI::App& app, Action& run);
void addUdpKeyCommand(CLI::App& app, Action& run);

}  // namespace walker::ctl
