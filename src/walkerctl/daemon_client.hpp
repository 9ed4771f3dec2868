#pragma once
// What walkerctl's daemon commands share (daemon_commands.cpp, monitor_command.cpp): their
// options, one request to walkerd judged and rendered, the time of day for a report.
#include <string>

#include <nlohmann/json.hpp>

namespace walker::ctl {

struct DaemonOptions {
  std::string socket;  // --socket (before or after the command's name)
  std::string config = "config/walkerd.toml";
  bool config_given = false;
  bool json = false;
  int timeout_ms = 2000;
};

// ordered_json: a reply is rendered in the daemon's order, which is the order it chose to show.
using Json = nlohmann::ordered_json;

struct Outcome {
  int code = 0;         // kExitOk, kExitFailure, kExitUsage
  std::string raw;      // the reply line, when there was one
  std::string text;     // the rendering, when ok
  std::string problem;  // the message for stderr, when not ok
  Json reply;           // the reply, when ok
};

/// One request: the reply judged and rendered.
Outcome ask(const std::string& socket, const std::string& line, int timeout_ms);
/// The reply as indented "key: value" lines (`status` without --json).
std::string renderText(const Json& reply);
/// The local time, HH:MM:SS.
std::string clockTime();

/// walkerctl monitor: `count` polls of `status` every `interval_s` (0: until told to stop).
int monitor(const DaemonOptions& o, const std::string& socket, double interval_s, long count);

}  // namespace walker::ctl
