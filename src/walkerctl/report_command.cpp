// walkerctl report FILE.mcap [-o REPORT.html]: the therapist's session report
// (session_report.hpp, docs/telemetry.md "The session report") — one self-contained HTML page,
// by default FILE with .html for .mcap. What was read goes to stderr. Exit codes: 0 written (a
// recording cut off or partly damaged still gives a report, with a note on the page and here);
// 1 a recording without a session (one line saying so), a damaged file that yields no session,
// or the page could not be written; 2 bad usage, or not an MCAP file.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"

#include "walker/app/mcap_reader.hpp"
#include "walker/app/replace_file.hpp"
#include "walker/app/session_report.hpp"

namespace walker::ctl {

namespace {

struct Options {
  std::string file;
  std::string output;
};

std::string defaultOutput(const std::string& file) {
  return std::filesystem::path(file).replace_extension(".html").string();
}

int runCommand(Options o) {
  if (o.output.empty()) o.output = defaultOutput(o.file);
  std::error_code ec;
  if (std::filesystem::equivalent(o.file, o.output, ec)) {
    std::cerr << "walkerctl report: -o " << o.output << " is the recording itself\n";
    return kExitUsage;
  }
  app::Recording rec;
  try {
    rec = app::readRecording(o.file);
  } catch (const app::McapFormatError& e) {
    std::cerr << "walkerctl report: " << e.what() << "\n";
    return kExitUsage;
  }
  const app::SessionReport report = app::sessionReport(rec);
  if (!report.figures.has_session) {
    std::cerr << o.file << ": " << report.figures.no_session << "\n";
    return kExitFailure;
  }
  // Atomically, not durably: a report can be made again from its recording.
  if (const auto error = app::replaceFile(o.output, report.html, {.mode = {}, .durable = false})) {
    std::cerr << "walkerctl report: " << error->message() << "\n";
    return kExitFailure;
  }
  for (const std::string& note : report.figures.notes)
    std::cerr << o.file << ": " << note << "\n";
  std::cerr << o.output << ": session report of " << o.file << " (" << report.figures.cycles
            << " cycles, " << report.figures.events.size() << " events, "
            << report.figures.repetitions.size() << " ACTIVE repetitions)\n";
  return kExitOk;
}

}  // namespace

void addReportCommand(CLI::App& app, Action& run) {
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "report",
      "The therapist's session report of an MCAP recording: one self-contained HTML page");
  cmd->add_option("file", o->file, "MCAP recording written by walkerd or --telemetry FILE.mcap")
      ->required();
  cmd->add_option("-o,--output", o->output,
                  "Write the page here (default: the recording's name with .html)");
  cmd->callback([o, &run] { run = [o] { return runCommand(*o); }; });
}

}  // namespace walker::ctl
