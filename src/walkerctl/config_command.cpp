// walkerctl config: the configuration as walkerd sees it (SPEC §10), from the configuration
// table (walker/app/config_table.hpp).
//   config check FILE [--set KEY=VALUE]...  what walkerd checks at start, without opening a
//       device: every key (type, range, cross-key rules), then the files the configuration
//       names (path CSV, fall model, HMAC keys). Exit 0 and "FILE: valid", or exit 2 and one
//       line per problem on stderr, each naming its key.
//   config defaults                         the documented default file (config/walkerd.toml
//       is this output, byte for byte).
//   config diff OLD NEW                     the keys whose values differ, and whether walkerd
//       applies each on SIGHUP ("reloadable") or needs a restart.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "walker/app/config_table.hpp"
#include "walker/app/fall_model_file.hpp"
#include "walker/app/hal_config.hpp"
#include "walker/app/walker_config.hpp"
#include "walker/predict/fall_predictor.hpp"

namespace walker::ctl {

namespace {

struct CheckOptions {
  std::string file;
  std::vector<std::string> overrides;
};

struct DiffOptions {
  std::string old_file;
  std::string new_file;
};

/// The files a valid configuration names: each must be usable, as walkerd would find at start.
std::vector<std::string> fileProblems(const app::WalkerConfig& cfg) {
  std::vector<std::string> problems;
  try {
    app::makePath(cfg.path);
  } catch (const app::ConfigError& e) {
    problems.push_back(cfg.path.kind == "csv" ? "path.csv.file: " + std::string(e.what())
                                              : e.what());
  }
  if (cfg.fall.enabled) {
    try {
      const predict::FallModel model = app::loadFallModel(cfg.fall.model_file);
      const auto predictor =
          std::make_unique<predict::FallPredictor>(model, cfg.fall.predictorConfig());
    } catch (const std::exception& e) {  // FallModelError, or a model this mounting cannot use
      problems.push_back("fall.model_file: " + std::string(e.what()));
    }
  }
  try {  // both name their key in the message
    const auto receiver = app::udpAuthenticator(cfg.hal.udp);
    const auto signer = app::walkersimSigner(cfg.hal.udp, cfg.walkersim);
  } catch (const app::ConfigError& e) {
    problems.emplace_back(e.what());
  }
  return problems;
}

/// Prints a ConfigError: one line per problem, each prefixed with the file.
int refuse(const std::string& file, const app::ConfigError& e) {
  if (e.problems().empty()) {
    std::cerr << e.what() << "\n";  // a missing file or a syntax error already names the file
  } else {
    for (const auto& p : e.problems())
      std::cerr << file << ": " << p << "\n";
  }
  return kExitUsage;
}

int runCheck(const CheckOptions& o) {
  app::WalkerConfig cfg;
  try {
    cfg = app::loadConfig(o.file, o.overrides);
  } catch (const app::ConfigError& e) {
    return refuse(o.file, e);
  }
  const std::vector<std::string> problems = fileProblems(cfg);
  if (!problems.empty()) return refuse(o.file, app::ConfigError(o.file, problems));
  std::cout << o.file << ": valid\n";
  return kExitOk;
}

int runDiff(const DiffOptions& o) {
  std::vector<app::ConfigChange> changes;
  try {
    changes = app::diffConfig(app::loadConfig(o.old_file), app::loadConfig(o.new_file));
  } catch (const app::ConfigError& e) {
    std::cerr << e.what() << "\n";
    return kExitUsage;
  }
  for (const auto& c : changes)
    std::cout << c.key << ": " << c.from << " -> " << c.to << " ("
              << (c.reloadable ? "reloadable" : "needs a restart") << ")\n";
  if (changes.empty()) std::cout << "no differences\n";
  return kExitOk;
}

}  // namespace

void addConfigCommand(CLI::App& app, Action& run) {
  CLI::App* cmd = app.add_subcommand("config", "Check, print or compare walkerd configurations");
  cmd->require_subcommand(1);

  auto check = std::make_shared<CheckOptions>();
  CLI::App* c = cmd->add_subcommand(
      "check", "Check FILE as walkerd does at start (keys, ranges, the files it names)");
  c->add_option("file", check->file, "Configuration file")->required();
  c->add_option("--set", check->overrides, "Override a key first: key=value (TOML value)");
  c->callback([check, &run] { run = [check] { return runCheck(*check); }; });

  CLI::App* d = cmd->add_subcommand(
      "defaults", "Print the documented default configuration (config/walkerd.toml)");
  d->callback([&run] {
    run = [] {
      std::cout << app::defaultConfigText();
      return kExitOk;
    };
  });

  auto diff = std::make_shared<DiffOptions>();
  CLI::App* f = cmd->add_subcommand(
      "diff", "List the keys whose values differ between OLD and NEW, and which need a restart");
  f->add_option("old", diff->old_file, "Configuration file")->required();
  f->add_option("new", diff->new_file, "Configuration file")->required();
  f->callback([diff, &run] { run = [diff] { return runDiff(*diff); }; });
}

}  // namespace walker::ctl
