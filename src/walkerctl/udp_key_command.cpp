// walkerctl udp-key FILE: a new random HMAC-SHA256 key for the speed and pose datagrams
// (hal.udp.hmac_key_file, docs/protocols.md), as walkerd accepts it: hex text in a regular file
// that only its owner may read (created 0600, never over an existing file). The same file goes to
// the senders (tools/walker_udp_send.py --key-file, walkersim). The key is never printed.
#include <cerrno>
#include <cstring>
#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "walker/hal/hmac_sha256.hpp"

namespace walker::ctl {

namespace {

int run(const std::string& path) {
  const int e = hal::createHmacKeyFile(path);
  if (e == EEXIST) {
    std::cerr
        << "walkerctl udp-key: " << path
        << ": exists; a key is never overwritten (the senders may have it): remove it first\n";
    return kExitUsage;
  }
  if (e != 0) {
    std::cerr << "walkerctl udp-key: " << path << ": " << std::strerror(e) << "\n";
    return kExitFailure;
  }
  std::cout << path << ": new " << 8 * hal::kRandomKeySize
            << "-bit HMAC-SHA256 key, mode 0600; give the same file to the senders\n";
  return kExitOk;
}

}  // namespace

void addUdpKeyCommand(CLI::App& app, Action& run_action) {
  auto path = std::make_shared<std::string>();
  CLI::App* c = app.add_subcommand(
      "udp-key", "write a new random key for hal.udp.hmac_key_file (0600, never overwrites)");
  c->add_option("file", *path, "the key file to create")->required();
  c->callback([path, &run_action] { run_action = [path] { return run(*path); }; });
}

}  // namespace walker::ctl
