#include "command_handler.hpp"

#include <chrono>
#include <thread>

#include "walker/app/control_protocol.hpp"
#include "walker/app/mcap_telemetry.hpp"

namespace walker::daemon {

namespace {

control::OperatorCommand operatorCommand(app::ControlCommand c) {
  switch (c) {
    case app::ControlCommand::kModeTrack:
      return control::OperatorCommand::kTrack;
    case app::ControlCommand::kModeActive:
      return control::OperatorCommand::kActive;
    case app::ControlCommand::kModeStop:
      return control::OperatorCommand::kStop;
    case app::ControlCommand::kArm:
      return control::OperatorCommand::kArm;
    case app::ControlCommand::kDisarm:
      return control::OperatorCommand::kDisarm;
    case app::ControlCommand::kResetFault:
      return control::OperatorCommand::kResetFault;
    default:
      return control::OperatorCommand::kNone;
  }
}

}  // namespace

CommandHandler::CommandHandler(Channels& channels, DaemonInfo info, int reply_timeout_ms)
    : ch_(channels), info_(std::move(info)), reply_timeout_ms_(reply_timeout_ms) {}

std::string CommandHandler::status() const {
  StatusSnapshot s;
  bool loaded = false;
  for (int i = 0; i < 1000 && !loaded; ++i) {  // a store is a few hundred ns: rarely retried
    loaded = ch_.status.tryLoad(s);
    if (!loaded) std::this_thread::yield();
  }
  nlohmann::ordered_json j;
  j["ok"] = true;
  j["walkerd"] = {{"version", info_.version},
                  {"pid", info_.pid},
                  {"config", info_.config},
                  {"simulated", info_.sim},
                  {"telemetry_file", info_.telemetry_file},
                  {"realtime_warnings", info_.realtime_warnings}};
  if (server_ != nullptr) {
    const app::ControlServerStats c = server_->stats();
    j["control_socket"] = {{"connected", c.connected},
                           {"accepted", c.accepted},
                           {"requests", c.requests},
                           {"refused_permission", c.refused_permission},
                           {"closed_garbage", c.closed_garbage},
                           {"closed_overlong", c.closed_overlong},
                           {"closed_stalled", c.closed_stalled},
                           {"closed_too_many", c.closed_too_many},
                           {"errors", c.errors}};
  }
  if (!info_.telemetry_file.empty())
    j["telemetry"] = {
        {"records_written", ch_.telemetry_written.load(std::memory_order_relaxed)},
        {"records_lost", ch_.telemetry_lost.load(std::memory_order_relaxed)},
        {"imu_samples_lost", ch_.imu.refused()},
        {"file",
         info_.recording != nullptr ? info_.recording->currentFile() : info_.telemetry_file},
        {"recordings_removed", ch_.recordings_removed.load(std::memory_order_relaxed)}};
  if (!info_.metrics_file.empty())
    j["metrics"] = {{"textfile", info_.metrics_file},
                    {"written", ch_.metrics_written.load(std::memory_order_relaxed)},
                    {"write_failures", ch_.metrics_failures.load(std::memory_order_relaxed)},
                    {"failing", ch_.metrics_failing.load(std::memory_order_relaxed)}};
  if (!loaded || ch_.status.version() <= 1) {
    j["loop"] = "starting";
    return j.dump();
  }
  const nlohmann::ordered_json body = statusJson(s);
  for (auto it = body.begin(); it != body.end(); ++it)
    j[it.key()] = it.value();
  j["fault_injection"]["enabled"] = info_.fault_injection;
  return j.dump();
}

std::string CommandHandler::command(control::OperatorCommand c, const char* name) {
  CommandRequest r;
  r.command = c;
  return ask(r, name);
}

std::string CommandHandler::inject(const app::ControlRequest& request) {
  const char* name = app::toString(request.command);
  if (!info_.fault_injection)
    return app::controlErrorReply(std::string(name) +
                                  " refused: fault injection is off (daemon.fault_injection = "
                                  "false; a walker with a patient never has it on)");
  CommandRequest r;
  r.injection.cycles = request.cycles;
  if (request.command == app::ControlCommand::kInjectQpFailure) {
    r.injection.kind = Injection::Kind::kQpFailure;
  } else {
    // The simulated walker's virtual clock never overruns (LoopOptions::compute_overruns).
    if (info_.sim)
      return app::controlErrorReply(std::string(name) +
                                    " refused: a simulated walker's virtual clock has no "
                                    "deadlines to miss");
    r.injection.kind = Injection::Kind::kOverrun;
  }
  return ask(r, name);
}

double CommandHandler::loopTime() const {
  StatusSnapshot s;
  for (int i = 0; i < 1000; ++i) {
    if (ch_.status.tryLoad(s)) return s.t_s;
    std::this_thread::yield();
  }
  return 0.0;
}

std::string CommandHandler::mark(const app::ControlRequest& request) {
  const char* label = app::markLabel(request.command);
  if (info_.recording == nullptr)
    return app::controlErrorReply(
        std::string("mark ") + label +
        ": walkerd records nothing (daemon.telemetry_file and daemon.recording.dir are empty)");
  const std::string file = info_.recording->currentFile();
  if (!file.ends_with(".mcap") && !file.empty())
    return app::controlErrorReply(std::string("mark ") + label + ": the recording " + file +
                                  " has no marks channel (record as .mcap)");
  const double now = loopTime();
  const double at = request.at_s >= 0.0 ? request.at_s : now;
  std::string json = R"({"t_s":)";
  app::appendJsonNumber(json, now);
  json += R"(,"at_s":)";
  app::appendJsonNumber(json, at);
  json += R"(,"label":)";
  app::appendJsonString(json, label);
  json += R"(,"patient_id":)";
  app::appendJsonString(json, info_.patient_id);
  json += '}';
  info_.recording->note(app::RecordingNote::kMark, now, json);
  nlohmann::ordered_json j;
  j["ok"] = true;
  j["mark"] = label;
  j["at_s"] = at;
  j["t_s"] = now;
  j["file"] = file;
  return j.dump();
}

std::string CommandHandler::ask(CommandRequest request, const char* name) {
  const std::uint64_t seq = ch_.next_seq.fetch_add(1);
  request.seq = seq;
  if (!ch_.commands.tryPush(request))
    return app::controlErrorReply(std::string(name) + ": the loop's command queue is full");
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(reply_timeout_ms_);
  CommandReply r;
  while (std::chrono::steady_clock::now() < deadline) {
    if (ch_.reply.tryLoad(r) && r.seq == seq) {
      if (info_.recording != nullptr && request.injection.kind == Injection::Kind::kNone) {
        std::string json = R"({"t_s":)";
        app::appendJsonNumber(json, r.t_s);
        json += R"(,"seq":)" + std::to_string(seq) + R"(,"command":)";
        app::appendJsonString(json, name);
        json += R"(,"result":)";
        app::appendJsonString(json, control::toString(r.result));
        json += R"(,"refused_by":)";
        app::appendJsonString(json, control::toString(r.refused_by));
        json += '}';
        info_.recording->note(app::RecordingNote::kCommand, r.t_s, json);
      }
      if (r.result == control::CommandResult::kAccepted) {
        nlohmann::ordered_json j;
        j["ok"] = true;
        j["command"] = name;
        j["mode"] = control::toString(r.mode);
        if (request.injection.kind != Injection::Kind::kNone) {
          j["cycles"] = request.injection.cycles;
          j["t_s"] = r.t_s;  // the first cycle it acts on, on the telemetry's clock
        }
        return j.dump();
      }
      std::string why = std::string(name) + " refused: " + control::toString(r.result);
      if (r.refused_by != control::Cause::kNone)
        why += std::string(" (") + control::toString(r.refused_by) + ")";
      return app::controlErrorReply(why);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return app::controlErrorReply(std::string(name) + ": the loop did not answer within " +
                                std::to_string(reply_timeout_ms_) + " ms");
}

std::string CommandHandler::handle(const app::ControlRequest& request,
                                   const app::PeerCredentials&) {
  switch (request.command) {
    case app::ControlCommand::kStatus:
      return status();
    case app::ControlCommand::kPing:
      return R"({"ok":true,"pong":true})";
    case app::ControlCommand::kTelemetry: {
      nlohmann::ordered_json j;
      j["ok"] = true;
      j["file"] =
          info_.recording != nullptr ? info_.recording->currentFile() : info_.telemetry_file;
      return j.dump();
    }
    case app::ControlCommand::kInjectQpFailure:
    case app::ControlCommand::kInjectOverrun:
      return inject(request);
    case app::ControlCommand::kMarkFall:
    case app::ControlCommand::kMarkNearFall:
    case app::ControlCommand::kMarkNoFall:
      return mark(request);
    default:
      return command(operatorCommand(request.command), app::toString(request.command));
  }
}

}  // namespace walker::daemon
