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

/// --config, --socket, --timeout, --json: accepted before the command's name as after it, for
/// the commands that take them (global_options.cpp). Add them first; apply them after parsing.
void addGlobalOptions(CLI::App& app);
/// Hands what was given before the command's name to the command's own option; throws
/// CLI::ValidationError for one the command does not take or that was given on both sides.
void applyGlobalOptions(CLI::App& app);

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
void addReportCommand(CLI::App& app, Action& run);
void addConfigCommand(CLI::App& app, Action& run);
void addUdpKeyCommand(CLI::App& app, Action& run);

}  // namespace walker::ctl
