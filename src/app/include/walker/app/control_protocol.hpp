#pragma once
// The control socket's request protocol (docs/daemon.md, "Control socket"): one request per
// line — printable ASCII, at most kMaxControlLineBytes with its '\n' — and one reply per
// request, a single-line JSON object: {"ok":true, ...} or {"ok":false,"error":"<message>"}.
// Pure parsing over a string_view (no I/O), so it is unit-tested and fuzzed alone; the server
// (control_server.hpp) frames the lines and calls it.
//
// Requests (words separated by spaces or tabs, case-insensitive, surrounding blanks and a
// trailing '\r' ignored):
//   status | telemetry | ping                      read-only
//   mode stop | disarm                             only ever stop the walker: anyone who may
//                                                  connect may send them
//   mode track | mode active | arm | reset-fault   move the walker: root, walkerd's user or
//                                                  the control group only (movesTheRobot)
//   inject qp-failure N | inject overrun N         fault injection (docs/daemon.md, "Fault
//                                                  injection"): the next N MPC solves fail, or
//                                                  the loop computes past its period for N
//                                                  cycles; the control group only, and refused
//                                                  by the daemon unless daemon.fault_injection
//   mark fall|near-fall|no-fall [T]                what happened, for the recording (and the
//                                                  fall model's retraining): at T seconds on
//                                                  the recording's clock, else now
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace walker::app {

/// The longest request line, its '\n' included.
inline constexpr std::size_t kMaxControlLineBytes = 256;

enum class ControlCommand : std::uint8_t {
  kStatus,
  kModeTrack,
  kModeActive,
  kModeStop,
  kArm,
  kDisarm,
  kResetFault,
  kTelemetry,  // the daemon answers with its telemetry file's path
  kPing,
  kInjectQpFailure,  // inject qp-failure N
  kInjectOverrun,    // inject overrun N
  kMarkFall,         // mark fall [T]
  kMarkNearFall,     // mark near-fall [T]
  kMarkNoFall,       // mark no-fall [T]
};
inline constexpr std::size_t kControlCommandCount = 14;

/// The most cycles one injection may last (10 s at 100 Hz): a typo must not fail the loop for
/// hours.
inline constexpr std::uint32_t kMaxInjectedCycles = 1000;

struct ControlRequest {
  ControlCommand command;
  std::uint32_t cycles = 0;  // inject: 1 … kMaxInjectedCycles; 0 for every other command
  double at_s = -1.0;        // mark: the moment marked (>= 0), or -1: the mark's own time
};

/// True for mark fall / near-fall / no-fall.
bool isMark(ControlCommand c) noexcept;
/// "fall", "near-fall", "no-fall" (the recording's label); "" for any other command.
const char* markLabel(ControlCommand c) noexcept;

/// True for the commands that take a number of cycles (inject …).
bool takesCycles(ControlCommand c) noexcept;

/// Parses one line (without its '\n'); on failure returns nullopt and sets `error` to a message
/// naming what was wrong (the byte and its offset, the unknown word, the missing argument).
std::optional<ControlRequest> parseControlRequest(std::string_view line, std::string& error);

/// True for the commands that can set the walker in motion: mode track/active, arm,
/// reset-fault.
bool movesTheRobot(ControlCommand c) noexcept;

/// The request word(s): "status", "mode track", "reset-fault", "inject overrun", ...
const char* toString(ControlCommand c) noexcept;

/// The request as a line that parses back to it: the words, then the cycles where it takes them.
std::string requestLine(const ControlRequest& r);

/// {"ok":true}
std::string controlOkReply();
/// {"ok":false,"error":"<message>"}, with "malformed":true when the request itself could not
/// be parsed (walkerctl exits 2 for those, 1 for any other refusal).
std::string controlErrorReply(std::string_view message, bool malformed = false);

}  // namespace walker::app
