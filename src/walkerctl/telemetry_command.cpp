// walkerctl telemetry [FILE] [-o OUT.csv] [--socket PATH]: an MCAP recording, a binary telemetry
// file or the flight recorder's ring (docs/telemetry.md) as the CSV that `--telemetry run.csv`
// would have written, on stdout or in OUT; without FILE, the file the running walkerd writes (asked
// over its control socket; a CSV file is copied as it is). What was read and anything the reader
// had to skip go to stderr, naming the file. Exit codes: 0 converted (an unfinished last block —
// the writer was killed — is ignored and said so); 1 damaged blocks were skipped (the CSV holds
// every intact record) or the output could not be written; 2 not a telemetry file this reader can
// read (signature, version, header), unreadable, or bad usage. An MCAP recording that ends without
// its summary (killed, a power cut), is damaged, or has messages that do not fit their channel's
// schema is converted as far as it reads and exits 1, naming the byte offset or the channel.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>
#include "commands.hpp"

#include "walker/app/binary_telemetry.hpp"
#include "walker/app/control_client.hpp"
#include "walker/app/csv_telemetry.hpp"
#include "walker/app/flight_recorder.hpp"
#include "walker/app/mcap_reader.hpp"

namespace walker::ctl {

namespace {

struct Options {
  std::string file;
  std::string output;
  std::string socket = app::kDefaultControlSocket;
};

/// The telemetry file of the running daemon, or "" with the reason in `error`.
std::string daemonTelemetryFile(const std::string& socket, std::string& error) {
  const auto reply = app::requestDaemon(socket, "telemetry", error);
  if (!reply) return "";
  const auto j = nlohmann::json::parse(*reply, nullptr, false);
  if (j.is_discarded() || !j.value("ok", false) || !j.contains("file") || !j["file"].is_string()) {
    error = "walkerd answered without a telemetry file: " + *reply;
    return "";
  }
  std::string file = j["file"].get<std::string>();
  if (file.empty()) error = "walkerd writes no telemetry (daemon.telemetry_file is empty)";
  return file;
}

bool isCsv(const std::string& path) {
  return path.size() >= 4 && path.compare(path.size() - 4, 4, ".csv") == 0;
}

bool sameFile(const std::string& a, const std::string& b) {
  std::error_code ec;
  return std::filesystem::equivalent(a, b, ec);
}

/// `records` rows of `names.size()` values as CSV, to -o or stdout; false (said) when the
/// output cannot be written.
bool writeCsv(const Options& o, const std::vector<std::string>& names,
              const std::vector<double>& values, std::size_t records) {
  std::string text = app::csvHeaderOf(names) + "\n";
  const std::size_t fields = names.size();
  for (std::size_t r = 0; r < records; ++r) {
    app::appendCsvRow(text, std::span<const double>(values).subspan(r * fields, fields));
    text += '\n';
  }
  std::ofstream file;
  if (!o.output.empty()) file.open(o.output, std::ios::binary | std::ios::trunc);
  std::ostream& out = o.output.empty() ? std::cout : file;
  out << text;
  out.flush();
  if (!out) {
    std::cerr << "walkerctl telemetry: " << (o.output.empty() ? "stdout" : o.output)
              << ": write failed\n";
    return false;
  }
  return true;
}

/// The flight recorder's ring (daemon.flight_recorder) as CSV, oldest record first.
int convertFlightRecorder(const Options& o) {
  app::FlightRecording rec;
  try {
    rec = app::readFlightRecorder(o.file);
  } catch (const std::runtime_error& e) {
    std::cerr << "walkerctl telemetry: " << e.what() << "\n";
    return kExitUsage;
  }
  if (!writeCsv(o, rec.names, rec.values, rec.records)) return kExitFailure;
  std::cerr << o.file << ": flight recorder, " << rec.records << " records";
  if (rec.records > 0)
    std::cerr << " (cycles " << rec.first_sequence << " to " << rec.last_sequence << ")";
  std::cerr << ", " << rec.empty_slots << " empty slots, " << rec.torn_slots << " torn (skipped)\n";
  return rec.torn_slots > 0 ? kExitFailure : kExitOk;
}

bool isMcap(const std::string& path) {
  return path.size() >= 5 && path.compare(path.size() - 5, 5, ".mcap") == 0;
}

/// An MCAP recording's /walker/cycle channel as CSV (its own field list, nulls as nan); what was
/// read, where reading stopped and any message that does not fit its schema on stderr.
int convertMcap(const Options& o) {
  app::Recording rec;
  try {
    rec = app::readRecording(o.file);
  } catch (const app::McapFormatError& e) {
    std::cerr << "walkerctl telemetry: " << e.what() << "\n";
    return kExitUsage;
  }
  if (!writeCsv(o, rec.cycle_fields, rec.cycle_values, rec.cycles)) return kExitFailure;
  const std::size_t fields = rec.cycle_fields.size();
  const app::McapFile& f = rec.file;
  std::cerr << o.file << ": " << rec.cycles << " records (" << fields << " fields), "
            << rec.imu.size() << " raw IMU samples, " << rec.events.size() << " events, "
            << rec.commands.size() << " commands, " << rec.marks.size() << " marks in " << f.chunks
            << " chunks; " << f.bytes << " bytes ("
            << (f.bytes > 0
                    ? static_cast<double>(f.uncompressed_bytes) / static_cast<double>(f.bytes)
                    : 0.0)
            << "x compressed), " << (f.complete ? "closed by its writer" : "not closed") << "\n";
  for (const std::string& e : rec.schema_errors)
    std::cerr << o.file << ": schema mismatch: " << e << "\n";
  if (f.problem) {
    const double last = rec.cycles > 0 ? rec.value(rec.cycles - 1, "t_s") : 0.0;
    std::cerr << o.file << ": "
              << (f.problem->kind == app::McapProblem::Kind::kTruncated ? "truncated" : "corrupt")
              << " at byte " << f.problem->offset << ": " << f.problem->what
              << "; read up to the record at t = " << last << " s\n";
  }
  return f.problem || !rec.schema_errors.empty() ? kExitFailure : kExitOk;
}

int runCommand(Options o) {
  if (o.file.empty()) {
    std::string error;
    o.file = daemonTelemetryFile(o.socket, error);
    if (o.file.empty()) {
      std::cerr << "walkerctl telemetry: " << error << "\n";
      return kExitFailure;
    }
  }
  if (isCsv(o.file)) {  // already CSV: as it is
    std::ifstream in(o.file, std::ios::binary);
    std::ofstream file;
    if (!o.output.empty()) file.open(o.output, std::ios::binary | std::ios::trunc);
    std::ostream& out = o.output.empty() ? std::cout : file;
    out << in.rdbuf();
    if (!in || !out) {
      std::cerr << "walkerctl telemetry: " << o.file << ": cannot copy\n";
      return kExitFailure;
    }
    return kExitOk;
  }
  if (app::isFlightRecorderFile(o.file)) return convertFlightRecorder(o);
  if (isMcap(o.file)) return convertMcap(o);
  std::unique_ptr<app::BinaryTelemetryReader> reader;
  try {
    reader = std::make_unique<app::BinaryTelemetryReader>(o.file);
  } catch (const std::runtime_error& e) {  // TelemetryFormatError included
    std::cerr << "walkerctl telemetry: " << e.what() << "\n";
    return kExitUsage;
  }
  if (!o.output.empty() && sameFile(o.file, o.output)) {
    std::cerr << "walkerctl telemetry: -o " << o.output << " is the input file itself\n";
    return kExitUsage;
  }
  std::ofstream file;
  if (!o.output.empty()) {
    file.open(o.output, std::ios::binary | std::ios::trunc);
    if (!file) {
      std::cerr << "walkerctl telemetry: " << o.output << ": cannot create\n";
      return kExitFailure;
    }
  }
  std::ostream& out = o.output.empty() ? std::cout : file;
  app::TelemetryReadReport report;
  try {
    report = app::convertTelemetryToCsv(*reader, out);
  } catch (const std::runtime_error& e) {
    if (!out) {
      std::cerr << "walkerctl telemetry: " << (o.output.empty() ? "stdout" : o.output)
                << ": write failed\n";
    } else {
      std::cerr << "walkerctl telemetry: " << e.what() << "\n";  // a read error, naming the file
    }
    return kExitFailure;
  }
  std::cerr << report.describe(o.file);
  return report.corrupt() ? kExitFailure : kExitOk;
}

}  // namespace

void addTelemetryCommand(CLI::App& app, Action& run) {
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "telemetry",
      "Convert an MCAP recording (.mcap), a binary telemetry file (.wtl) or the flight recorder "
      "(.wfr) to CSV, reporting any damage");
  cmd->add_option("file", o->file,
                  "Telemetry file written by walkerd or --telemetry (default: ask the running "
                  "walkerd for its file)");
  cmd->add_option("-o,--output", o->output, "Write the CSV here (default: stdout)");
  cmd->add_option("--socket", o->socket, "walkerd's control socket (without FILE)")
      ->capture_default_str();
  cmd->callback([o, &run] { run = [o] { return runCommand(*o); }; });
}

}  // namespace walker::ctl
