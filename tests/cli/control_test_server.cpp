// control_test_server SOCKET [--mode OCTAL] [--group NAME] -- COMMAND...
// The real ControlServer on SOCKET with a canned handler (a pretend walkerd: mode, armed,
// status with nested objects and arrays), for the CLI tests of walkerctl's daemon commands.
// Runs COMMAND while serving, then prints the server's counters on stderr and exits with
// COMMAND's exit status — no readiness polling, no background process to clean up.
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "walker/app/control_server.hpp"

extern char** environ;

namespace {

using walker::app::ControlCommand;

class CannedWalkerd final : public walker::app::ControlHandler {
 public:
  std::string handle(const walker::app::ControlRequest& request,
                     const walker::app::PeerCredentials& peer) override {
    nlohmann::ordered_json reply = {{"ok", true}};
    switch (request.command) {
      case ControlCommand::kStatus:
        reply["mode"] = mode_;
        reply["armed"] = armed_;
        reply["loop"] = {{"rate_hz", 100}, {"cycles", 4242}, {"overruns", 0}};
        reply["fall"] = {{"probability", 0.02}, {"alarm", false}};
        reply["faults"] = nlohmann::ordered_json::array();
        reply["histogram_us"] = {1, 2, 3};
        reply["peer"] = {{"uid", peer.uid}, {"may_move", peer.may_move}};
        break;
      case ControlCommand::kModeTrack:
        mode_ = "TRACK";
        reply["mode"] = mode_;
        break;
      case ControlCommand::kModeActive:
        mode_ = "ACTIVE";
        reply["mode"] = mode_;
        break;
      case ControlCommand::kModeStop:
        mode_ = "IDLE";
        reply["mode"] = mode_;
        break;
      case ControlCommand::kArm:
      case ControlCommand::kDisarm:
        armed_ = request.command == ControlCommand::kArm;
        reply["armed"] = armed_;
        break;
      case ControlCommand::kResetFault:
        return walker::app::controlErrorReply("no fault is latched");
      case ControlCommand::kTelemetry:
        reply["file"] = "/var/lib/walkerd/telemetry.csv";
        break;
      case ControlCommand::kPing:
        reply["pong"] = true;
        break;
      case ControlCommand::kInjectQpFailure:
      case ControlCommand::kInjectOverrun:
        return walker::app::controlErrorReply("fault injection is off");
      case ControlCommand::kMarkFall:
      case ControlCommand::kMarkNearFall:
      case ControlCommand::kMarkNoFall:
        reply["mark"] = walker::app::markLabel(request.command);
        reply["at_s"] = request.at_s;
        break;
    }
    return reply.dump();
  }

 private:
  std::string mode_ = "IDLE";
  bool armed_ = false;
};

int usage() {
  std::fprintf(stderr,
               "usage: control_test_server SOCKET [--mode OCTAL] [--group NAME] -- "
               "COMMAND...\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) return usage();
  walker::app::ControlServerOptions options;
  options.path = argv[1];
  int i = 2;
  for (; i < argc && std::strcmp(argv[i], "--") != 0; i += 2) {
    if (i + 1 >= argc) return usage();
    if (std::strcmp(argv[i], "--mode") == 0)
      options.mode = static_cast<unsigned>(std::strtoul(argv[i + 1], nullptr, 8));
    else if (std::strcmp(argv[i], "--group") == 0)
      options.group = argv[i + 1];
    else
      return usage();
  }
  if (i + 1 >= argc) return usage();
  CannedWalkerd walkerd;
  walker::app::ControlServer server(options, walkerd, [](const std::string& line) {
    std::fprintf(stderr, "control_test_server: %s\n", line.c_str());
  });
  if (const std::string e = server.start(); !e.empty()) {
    std::fprintf(stderr, "control_test_server: %s\n", e.c_str());
    return 1;
  }
  pid_t pid = -1;
  if (::posix_spawnp(&pid, argv[i + 1], nullptr, nullptr, argv + i + 1, environ) != 0) {
    std::fprintf(stderr, "control_test_server: cannot run %s\n", argv[i + 1]);
    return 1;
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  server.stop();
  const auto s = server.stats();
  std::fprintf(stderr,
               "control_test_server: accepted=%llu requests=%llu refused_permission=%llu "
               "closed_garbage=%llu closed_overlong=%llu closed_stalled=%llu "
               "closed_too_many=%llu errors=%llu\n",
               static_cast<unsigned long long>(s.accepted),
               static_cast<unsigned long long>(s.requests),
               static_cast<unsigned long long>(s.refused_permission),
               static_cast<unsigned long long>(s.closed_garbage),
               static_cast<unsigned long long>(s.closed_overlong),
               static_cast<unsigned long long>(s.closed_stalled),
               static_cast<unsigned long long>(s.closed_too_many),
               static_cast<unsigned long long>(s.errors));
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1;
}
