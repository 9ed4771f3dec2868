#pragma once
// walkerd's answers on its control socket (docs/daemon.md, "Control socket"): status from the
// loop's last snapshot, the telemetry file's path, and the operator's commands — queued to the
// loop, which answers each at its next cycle with what the supervisor made of it — and, with
// daemon.fault_injection, the injected faults (queued the same way, lock-free); every operator
// command and its answer, and the therapist's marks, go to the recording (its note(), which
// takes a lock the loop never takes). Runs on the control server's thread; it never touches the
// loop's state, only Channels.
#include <string>

#include "channels.hpp"
#include "walker/app/control_server.hpp"
#include "walker/app/telemetry_file.hpp"

namespace walker::daemon {

struct DaemonInfo {
  std::string version;
  std::string config;
  std::string telemetry_file;
  bool sim = false;
  long pid = 0;
  std::vector<std::string> realtime_warnings;
  std::string metrics_file;      // the Prometheus textfile; "" = none
  bool fault_injection = false;  // daemon.fault_injection: `inject` is accepted
  /// The recording the commands and marks go to (nullptr: none); set before the server starts.
  app::TelemetryFileWriter* recording = nullptr;
  std::string patient_id;  // daemon.recording.patient_id, for the marks
};

class CommandHandler final : public app::ControlHandler {
 public:
  CommandHandler(Channels& channels, DaemonInfo info, int reply_timeout_ms = 2000);
  std::string handle(const app::ControlRequest& request, const app::PeerCredentials& peer) override;
  /// The server whose counters `status` reports; set before the server starts (its thread reads
  /// it, unsynchronised).
  void setServer(const app::ControlServer* server) noexcept { server_ = server; }

 private:
  std::string status() const;
  std::string command(control::OperatorCommand c, const char* name);
  std::string inject(const app::ControlRequest& request);
  std::string mark(const app::ControlRequest& request);
  /// The loop's time now (its last snapshot's t_s), for what is not a loop command.
  double loopTime() const;
  /// Queues `r` to the loop and waits for its answer: the reply, or an error reply.
  std::string ask(CommandRequest r, const char* name);

  Channels& ch_;
  DaemonInfo info_;
  const app::ControlServer* server_ = nullptr;
  int reply_timeout_ms_;
};

}  // namespace walker::daemon
