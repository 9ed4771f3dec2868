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
};
inline constexpr std::size_t kControlCommandCount = 9;

struct ControlRequest {
  ControlCommand command;
};

/// Parses one line (without its '\n'); on failure returns nullopt and sets `error` to a message
/// naming what was wrong (the byte and its offset, the unknown word, the missing argument).
std::optional<ControlRequest> parseControlRequest(std::string_view line, std::string& error);

/// True for the commands that can set the walker in motion: mode track/active, arm,
/// reset-fault.
bool movesTheRobot(ControlCommand c) noexcept;

/// The request word(s): "status", "mode track", "reset-fault", ...
const char* toString(ControlCommand c) noexcept;

/// {"ok":true}
std::string controlOkReply();
/// {"ok":false,"error":"<message>"}, with "malformed":true when the request itself could not
/// be parsed (walkerctl exits 2 for those, 1 for any other refusal).
std::string controlErrorReply(std::string_view message, bool malformed = false);

}  // namespace walker::app
