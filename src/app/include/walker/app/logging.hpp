#pragma once
// The daemon's log: spdlog as an asynchronous logger (SPEC §2: logging I/O happens on its own
// non-real-time thread), installed as spdlog's default logger so that spdlog::info(...) from any
// non-real-time thread goes through it. The real-time loop never calls spdlog: it pushes small
// fixed event structs through a util::SpscQueue, and a non-real-time thread turns them into log
// lines.
//
// Non-blocking: a log call formats the message, copies it into a bounded queue and returns; one
// worker thread writes the queue out. When the queue is full (a flood, a stalled terminal or
// journal), the oldest queued message is discarded and counted — droppedLogMessages() — so a
// caller never waits for space or for I/O (it holds the queue's mutex only for the push
// itself). Safe to call from any number of threads at once: each message is written whole.
//
// Destination: stderr with a timestamp, or — when the process runs as a systemd service with
// stderr connected to the journal — journald directly, with each message's priority (error = 3,
// warning = 4, info = 6, debug/trace = 7) and SYSLOG_IDENTIFIER. Detecting the journal follows
// sd_journal_stream_fd(3): systemd sets $JOURNAL_STREAM to "DEVICE:INODE" of the stream it
// connected; it is the journal only if that is what fd 2 still is (a child whose stderr was
// redirected inherits the variable but not the stream). Writing goes through spdlog's
// systemd sink, i.e. sd_journal_send(3) of libsystemd: the journal's own client, with
// structured fields instead of text prefixes, and messages of any length (it falls back to a
// memfd for large ones) — better than re-implementing the native protocol.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace walker::app {

enum class LogLevel { kTrace, kDebug, kInfo, kWarn, kError };

enum class LogDestination {
  kAuto,     // journald when stderr is the journal's stream, else stderr
  kStderr,   // always stderr
  kJournal,  // always journald
};

struct LogOptions {
  LogLevel level = LogLevel::kInfo;
  LogDestination destination = LogDestination::kAuto;
  std::size_t queue_capacity = 8192;   // messages held while the writer catches up
  std::string identifier = "walkerd";  // logger name and the journal's SYSLOG_IDENTIFIER
};

/// "trace", "debug", "info", "warn" (or "warning"), "error"; throws std::invalid_argument naming
/// the value and the choices otherwise.
LogLevel parseLogLevel(std::string_view text);
const char* toString(LogLevel level) noexcept;

/// True when `journal_stream` (the value of $JOURNAL_STREAM) is "DEVICE:INODE" in decimal and
/// names the file `fd` is open on; false for anything else (empty, malformed, another file).
bool journalStreamMatches(std::string_view journal_stream, int fd) noexcept;
/// journalStreamMatches(getenv("JOURNAL_STREAM"), 2).
bool stderrIsJournal() noexcept;

/// Installs the asynchronous logger as spdlog's default, replacing any earlier one (whose
/// queued messages are written out first). Throws std::invalid_argument for a zero capacity.
/// Returns where it logs (kAuto resolved).
LogDestination setUpLogging(const LogOptions& options);

/// Messages discarded because the queue was full, since the first setUpLogging().
std::uint64_t droppedLogMessages() noexcept;

/// Writes out every message logged before the call and waits (up to `timeout_ms`) until it is
/// written and the destination flushed: for shutdown, and before a process exits. True when
/// done in time.
bool flushLogging(int timeout_ms = 2000);

/// Writes out everything queued, stops the logging thread and leaves a synchronous stderr
/// logger in place: at the very end of main(), or before fork() without exec(). A later
/// setUpLogging() starts over.
void shutdownLogging();

}  // namespace walker::app
