#pragma once
// The client side of the control socket (docs/daemon.md, "Control socket"): one request, one
// reply. Used by walkerctl's daemon commands and by any tool that asks walkerd something.
#include <optional>
#include <string>
#include <string_view>

namespace walker::app {

/// Where walkerd listens when nothing else says (its config's default daemon.control_socket).
inline constexpr const char* kDefaultControlSocket = "/run/walkerd/control.sock";

/// Sends `request_line` (without its '\n') to the daemon at `socket_path` and returns its reply
/// line (without the '\n'); nullopt with `error` set when there is no reply. The messages are
/// for people: "walkerd is not running (no control socket at PATH)" when there is no socket or
/// nobody listens on it, "permission denied on the control socket PATH (...)" naming the
/// socket's owner, group and mode, a timeout after `timeout_ms` in all (connect, send,
/// receive).
std::optional<std::string> requestDaemon(const std::string& socket_path,
                                         std::string_view request_line, std::string& error,
                                         int timeout_ms = 2000);

}  // namespace walker::app
