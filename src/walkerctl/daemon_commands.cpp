// walkerctl's daemon commands: clients of walkerd's control socket (docs/daemon.md, "Control
// socket"). One request, one reply; the daemon decides what a reply contains, walkerctl renders
// any JSON object as indented "key: value" lines (or prints it as is with --json).
//   walkerctl status [--json]                      walkerctl monitor [--interval S] [--count N]
//                                                  (monitor_command.cpp)
//   walkerctl mode track|active|stop               walkerctl arm | disarm | reset-fault
//   walkerctl ping                                 walkerctl request LINE   (any request line)
//   walkerctl inject qp-failure|overrun N          (daemon.fault_injection only; docs/daemon.md)
//   walkerctl mark fall|near-fall|no-fall [--at T] (a label in the recording, docs/telemetry.md)
// each with --socket, --config, --timeout, --json, before the command's name or after it
// (global_options.cpp).
// Exit codes: 0 ok; 1 no daemon, no reply, or an {"ok":false} reply; 2 bad usage, a
// configuration that cannot be read, or a request the daemon refused as malformed.
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "commands.hpp"
#include "daemon_client.hpp"
#include "walker/app/config_reader.hpp"
#include "walker/app/control_client.hpp"
#include "walker/app/control_protocol.hpp"

namespace walker::ctl {

namespace {

/// --socket; else daemon.control_socket of --config; else (no such key, or the default config
/// file absent) the daemon's default. Only that key is read: a client does not judge the rest
/// of the daemon's configuration.
std::string socketPath(const DaemonOptions& o) {
  if (!o.socket.empty()) return o.socket;
  if (!o.config_given && !std::filesystem::exists(o.config)) return app::kDefaultControlSocket;
  const toml::table root = app::loadTomlFile(o.config);  // ConfigError names the file
  const toml::node* node = root.at_path("daemon.control_socket").node();
  if (node == nullptr) return app::kDefaultControlSocket;
  const auto path = node->value<std::string>();
  if (!path || path->empty())
    throw app::ConfigError(o.config + ": daemon.control_socket: expected a non-empty string");
  return *path;
}

/// Runs `action` with the socket's path; a configuration that cannot be read is bad input.
template <typename SocketAction>
int withSocket(const DaemonOptions& o, SocketAction action) {
  std::string socket;
  try {
    socket = socketPath(o);
  } catch (const app::ConfigError& e) {
    std::cerr << "walkerctl: " << e.what() << "\n";
    return kExitUsage;
  }
  return action(socket);
}

/// A value on one line: strings bare, arrays inline, objects inside arrays as compact JSON.
std::string inlineText(const Json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i > 0) out += ", ";
      out += v[i].is_object() ? v[i].dump() : inlineText(v[i]);
    }
    return out + "]";
  }
  return v.dump();
}

/// Nested objects as indented "key:" blocks, everything else as "key: value". The top-level
/// "ok" is left out: the exit code says it.
void renderObject(std::ostream& out, const Json& object, int indent) {
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  for (const auto& [key, value] : object.items()) {
    if (indent == 0 && key == "ok") continue;
    if (value.is_object() && !value.empty()) {
      out << pad << key << ":\n";
      renderObject(out, value, indent + 2);
    } else {
      out << pad << key << ": " << (value.is_object() ? "{}" : inlineText(value)) << "\n";
    }
  }
}

}  // namespace

std::string renderText(const Json& reply) {
  std::ostringstream out;
  renderObject(out, reply, 0);
  const std::string text = out.str();
  return text.empty() ? "ok\n" : text;
}

Outcome ask(const std::string& socket, const std::string& line, int timeout_ms) {
  Outcome o;
  std::string error;
  const auto reply = app::requestDaemon(socket, line, error, timeout_ms);
  if (!reply) return {kExitFailure, {}, {}, error, {}};
  o.raw = *reply;
  const auto parsed = Json::parse(*reply, nullptr, false);
  if (parsed.is_discarded() || !parsed.is_object() || !parsed.contains("ok") ||
      !parsed["ok"].is_boolean()) {
    o.code = kExitFailure;
    o.problem = "walkerd's reply to \"" + line +
                "\" is not a control-protocol JSON object: " + reply->substr(0, 200);
    return o;
  }
  if (!parsed["ok"].get<bool>()) {
    const bool malformed = parsed.contains("malformed") && parsed["malformed"] == true;
    o.code = malformed ? kExitUsage : kExitFailure;
    const auto it = parsed.find("error");
    o.problem = "walkerd refused \"" + line + "\": " +
                (it != parsed.end() && it->is_string() ? it->get<std::string>()
                                                       : std::string("(no error message)"));
    return o;
  }
  o.text = renderText(parsed);
  o.reply = parsed;
  return o;
}

namespace {

int requestOnce(const DaemonOptions& o, const std::string& socket, const std::string& line) {
  const Outcome r = ask(socket, line, o.timeout_ms);
  if (o.json && !r.raw.empty()) std::cout << r.raw << "\n";
  if (r.code != kExitOk) {
    std::cerr << "walkerctl: " << r.problem << "\n";
  } else if (!o.json) {
    std::cout << r.text;
  }
  return r.code;
}

}  // namespace

std::string clockTime() {
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  char text[16];
  std::strftime(text, sizeof text, "%H:%M:%S", &local);
  return text;
}

namespace {

/// The options every daemon command takes (before its name too: global_options.cpp).
void addCommonOptions(CLI::App* c, DaemonOptions& o) {
  c->add_option("--config", o.config,
                "walkerd's configuration; its daemon.control_socket is the default socket")
      ->each([&o](const std::string&) { o.config_given = true; });
  c->add_option("--socket", o.socket, "walkerd's control socket (default: from --config)");
  c->add_flag("--json", o.json, "print the daemon's reply as it is (one JSON object)");
  c->add_option("--timeout", o.timeout_ms, "milliseconds to wait for the daemon")
      ->check(CLI::Range(1, 600000));
}

}  // namespace

void addDaemonCommands(CLI::App& app, Action& run) {
  auto o = std::make_shared<DaemonOptions>();
  const auto simple = [&](const char* name, const char* help, const char* request) {
    CLI::App* c = app.add_subcommand(name, help);
    addCommonOptions(c, *o);
    c->callback([o, &run, line = std::string(request)] {
      run = [o, line] {
        return withSocket(*o,
                          [&](const std::string& socket) { return requestOnce(*o, socket, line); });
      };
    });
  };
  simple("status", "walkerd's mode, health and timing (the daemon decides the content)", "status");
  simple("ping", "check that walkerd answers", "ping");
  simple("arm", "arm the walker (needs root, walkerd's user or the control group)", "arm");
  simple("disarm", "disarm the walker: stops it; allowed to anyone who may connect", "disarm");
  simple("reset-fault",
         "clear a latched SAFE_STOP (needs root, walkerd's user or the control group)",
         "reset-fault");

  CLI::App* mode = app.add_subcommand(
      "mode", "track | active (need root, walkerd's user or the control group) | stop (anyone)");
  auto mode_name = std::make_shared<std::string>();
  mode->add_option("mode", *mode_name, "track (prescribed path), active (training), stop")
      ->required()
      ->check(CLI::IsMember({"track", "active", "stop"}));
  addCommonOptions(mode, *o);
  mode->callback([o, mode_name, &run] {
    run = [o, mode_name] {
      return withSocket(*o, [&](const std::string& socket) {
        return requestOnce(*o, socket, "mode " + *mode_name);
      });
    };
  });

  CLI::App* inject = app.add_subcommand(
      "inject",
      "fault injection for tests: qp-failure N (the next N QP solves fail) or overrun N (N "
      "cycles compute past their period); only with daemon.fault_injection = true");
  auto kind = std::make_shared<std::string>();
  auto cycles = std::make_shared<int>(0);
  inject->add_option("kind", *kind, "qp-failure or overrun")
      ->required()
      ->check(CLI::IsMember({"qp-failure", "overrun"}));
  inject->add_option("cycles", *cycles, "how many")
      ->required()
      ->check(CLI::Range(1, static_cast<int>(app::kMaxInjectedCycles)));
  addCommonOptions(inject, *o);
  inject->callback([o, kind, cycles, &run] {
    run = [o, kind, cycles] {
      return withSocket(*o, [&](const std::string& socket) {
        return requestOnce(*o, socket, "inject " + *kind + " " + std::to_string(*cycles));
      });
    };
  });

  CLI::App* mark = app.add_subcommand(
      "mark",
      "mark what happened in the recording (fall, near-fall or no-fall): the label the fall "
      "model is retrained with (tools/train_fall.py --recordings)");
  auto label = std::make_shared<std::string>();
  auto at = std::make_shared<double>(-1.0);
  mark->add_option("label", *label, "fall, near-fall or no-fall")
      ->required()
      ->check(CLI::IsMember({"fall", "near-fall", "no-fall"}));
  mark->add_option("--at", *at,
                   "the moment it happened, in seconds on the recording's clock (walkerctl "
                   "status's t_s; default: now)")
      ->check(CLI::Range(0.0, 1e9));
  addCommonOptions(mark, *o);
  mark->callback([o, label, at, &run] {
    run = [o, label, at] {
      std::string line = "mark " + *label;
      if (*at >= 0.0) {
        char t[40];
        std::snprintf(t, sizeof t, " %.6f", *at);
        line += t;
      }
      return withSocket(*o,
                        [&](const std::string& socket) { return requestOnce(*o, socket, line); });
    };
  });

  CLI::App* raw = app.add_subcommand("request", "send one request line as it is (diagnostics)");
  auto line = std::make_shared<std::string>();
  raw->add_option("line", *line, "the request, e.g. \"status\"")->required();
  addCommonOptions(raw, *o);
  raw->callback([o, line, &run] {
    run = [o, line] {
      if (line->find('\n') != std::string::npos || line->size() >= app::kMaxControlLineBytes) {
        std::cerr << "walkerctl: a request is one line of at most " << app::kMaxControlLineBytes - 1
                  << " bytes\n";
        return kExitUsage;
      }
      return withSocket(*o,
                        [&](const std::string& socket) { return requestOnce(*o, socket, *line); });
    };
  });

  CLI::App* mon = app.add_subcommand(
      "monitor",
      "walkerd's status as one screen redrawn in place (q quits); not on a terminal: successive "
      "plain reports (--json: one reply per line)");
  auto interval = std::make_shared<double>(1.0);
  auto count = std::make_shared<long>(0);
  mon->add_option("--interval", *interval, "seconds between refreshes")
      ->check(CLI::Range(0.01, 3600.0));
  mon->add_option("--count", *count, "refreshes before exiting (0: until q, Ctrl-C or a signal)")
      ->check(CLI::NonNegativeNumber);
  addCommonOptions(mon, *o);
  mon->callback([o, interval, count, &run] {
    run = [o, interval, count] {
      return withSocket(
          *o, [&](const std::string& socket) { return monitor(*o, socket, *interval, *count); });
    };
  });
}

}  // namespace walker::ctl
