// walkerctl's global options: those that mean the same for every command that takes them —
// walkerd's configuration, its control socket, JSON output, how long to wait for the daemon —
// may come before the command's name as well as after it: `walkerctl --config F arm` is
// `walkerctl arm --config F`. Each command keeps its own definition (its --help lists it, its
// checks apply); the value given before the name is handed to that definition after parsing, as
// if it had been given after. A command that does not take the option refuses it, naming the
// commands that do; given on both sides it is refused too (which one was meant?).
#include <string>
#include <vector>

#include "commands.hpp"

namespace walker::ctl {

namespace {

struct GlobalOption {
  const char* name;
  const char* type;  // nullptr: a flag
  const char* help;
};

constexpr GlobalOption kGlobalOptions[] = {
    {"--config", "FILE", "walkerd's configuration file (the commands that read one)"},
    {"--socket", "PATH", "walkerd's control socket (the daemon commands, telemetry)"},
    {"--timeout", "MS", "milliseconds to wait for walkerd (the daemon commands)"},
    {"--json", nullptr, "print JSON instead of text (the commands that can)"},
};

/// The selected command, down to the innermost (`config check`: check).
CLI::App* selectedCommand(CLI::App& app) {
  CLI::App* c = &app;
  for (std::vector<CLI::App*> subs = c->get_subcommands(); !subs.empty();
       subs = c->get_subcommands())
    c = subs.front();
  return c;
}

/// `config check` for check: the names from the outermost command in.
std::string commandPath(const CLI::App* c) {
  std::vector<std::string> names;
  for (; c != nullptr && c->get_parent() != nullptr; c = c->get_parent())
    names.push_back(c->get_name());
  std::string path;
  for (auto it = names.rbegin(); it != names.rend(); ++it) {
    if (!path.empty()) path += ' ';
    path += *it;
  }
  return path;
}

/// The commands (nested ones by their whole name) that take `option`.
void takers(CLI::App& app, const std::string& option, std::string& out) {
  for (CLI::App* c : app.get_subcommands([](CLI::App*) { return true; })) {
    if (c->get_option_no_throw(option) != nullptr) {
      if (!out.empty()) out += ", ";
      out += commandPath(c);
    }
    takers(*c, option, out);
  }
}

}  // namespace

void addGlobalOptions(CLI::App& app) {
  for (const GlobalOption& g : kGlobalOptions) {
    const std::string help = std::string(g.help) + "; before or after the command";
    if (g.type == nullptr)
      app.add_flag(g.name, help);
    else
      app.add_option(g.name, help)->type_name(g.type);
  }
}

void applyGlobalOptions(CLI::App& app) {
  CLI::App* command = selectedCommand(app);
  if (command == &app) return;  // no command: CLI11 has already said so
  for (const GlobalOption& g : kGlobalOptions) {
    const CLI::Option* before = app.get_option(g.name);
    if (before->count() == 0) continue;
    CLI::Option* own = command->get_option_no_throw(g.name);
    if (own == nullptr) {
      std::string list;
      takers(app, g.name, list);
      throw CLI::ValidationError(g.name,
                                 commandPath(command) + " does not take it (" + list + " do)");
    }
    if (own->count() > 0)
      throw CLI::ValidationError(
          g.name, "given both before and after " + commandPath(command) + ": give it once");
    for (const std::string& value : before->results())
      own->add_result(value);
    own->run_callback();  // its conversion and checks, as for a value given after the name
  }
}

}  // namespace walker::ctl
