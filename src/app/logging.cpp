#include "walker/app/logging.hpp"

#include <sys/stat.h>

#include <spdlog/async.h>
#include <spdlog/async_logger.h>
#include <spdlog/sinks/sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/sinks/systemd_sink.h>
#include <spdlog/spdlog.h>

#include <charconv>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "walker/hal/io_result.hpp"

namespace walker::app {

namespace {

/// Forwards to the destination and counts the flushes the worker thread has completed, so
/// that flushLogging() can wait for the one it asked for (spdlog's async flush only enqueues).
class FlushCountingSink final : public spdlog::sinks::sink {
 public:
  explicit FlushCountingSink(std::shared_ptr<spdlog::sinks::sink> destination)
      : destination_(std::move(destination)) {}

  void log(const spdlog::details::log_msg& msg) override { destination_->log(msg); }
  void flush() override {
    destination_->flush();
    {
      const std::lock_guard lock(mutex_);
      ++flushes_;
    }
    flushed_.notify_all();
  }
  void set_pattern(const std::string& pattern) override { destination_->set_pattern(pattern); }
  void set_formatter(std::unique_ptr<spdlog::formatter> formatter) override {
    destination_->set_formatter(std::move(formatter));
  }

  std::uint64_t flushes() {
    const std::lock_guard lock(mutex_);
    return flushes_;
  }
  bool waitForFlushAfter(std::uint64_t before, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return flushed_.wait_for(lock, timeout, [&] { return flushes_ > before; });
  }

 private:
  std::shared_ptr<spdlog::sinks::sink> destination_;
  std::mutex mutex_;
  std::condition_variable flushed_;
  std::uint64_t flushes_ = 0;
};

struct LoggingState {
  // At exit in a program that never called shutdownLogging() (walkerd after a start error): the
  // pool first — its destructor lets the worker write out what is queued, then joins it — and
  // only then the logger and the sink it writes through. In declaration order the sink and the
  // logger went first, with the worker still running and nothing ordering its last write before
  // their destruction (ThreadSanitizer's report in cli.walkerd_second, `make tsan`).
  ~LoggingState() { pool.reset(); }

  std::mutex mutex;  // guards the members while a set-up replaces them
  std::shared_ptr<spdlog::details::thread_pool> pool;
  std::shared_ptr<spdlog::async_logger> logger;
  std::shared_ptr<FlushCountingSink> sink;
  std::uint64_t dropped_by_earlier_pools = 0;
};

LoggingState& state() {
  static LoggingState s;
  return s;
}

spdlog::level::level_enum spdlogLevel(LogLevel level) noexcept {
  switch (level) {
    case LogLevel::kTrace:
      return spdlog::level::trace;
    case LogLevel::kDebug:
      return spdlog::level::debug;
    case LogLevel::kInfo:
      return spdlog::level::info;
    case LogLevel::kWarn:
      return spdlog::level::warn;
    case LogLevel::kError:
      return spdlog::level::err;
  }
  return spdlog::level::info;
}

std::shared_ptr<spdlog::sinks::sink> destinationSink(LogDestination d, const std::string& ident) {
  if (d == LogDestination::kJournal) {
    // The journal stamps time, priority and identifier itself: the message alone.
    return std::make_shared<spdlog::sinks::systemd_sink_mt>(ident, false);
  }
  auto sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
  sink->set_pattern("%Y-%m-%d %H:%M:%S.%e %n[%P] %l: %v");
  return sink;
}

}  // namespace

LogLevel parseLogLevel(std::string_view text) {
  if (text == "trace") return LogLevel::kTrace;
  if (text == "debug") return LogLevel::kDebug;
  if (text == "info") return LogLevel::kInfo;
  if (text == "warn" || text == "warning") return LogLevel::kWarn;
  if (text == "error") return LogLevel::kError;
  throw std::invalid_argument("log level \"" + std::string(text) +
                              "\": expected trace, debug, info, warn or error");
}

const char* toString(LogLevel level) noexcept {
  switch (level) {
    case LogLevel::kTrace:
      return "trace";
    case LogLevel::kDebug:
      return "debug";
    case LogLevel::kInfo:
      return "info";
    case LogLevel::kWarn:
      return "warn";
    case LogLevel::kError:
      return "error";
  }
  return "info";
}

bool journalStreamMatches(std::string_view journal_stream, int fd) noexcept {
  const auto colon = journal_stream.find(':');
  if (colon == std::string_view::npos) return false;
  const auto number = [](std::string_view s, std::uint64_t& out) {
    const auto* end = s.data() + s.size();
    const auto r = std::from_chars(s.data(), end, out);
    return !s.empty() && r.ec == std::errc{} && r.ptr == end;
  };
  std::uint64_t device = 0;
  std::uint64_t inode = 0;
  if (!number(journal_stream.substr(0, colon), device) ||
      !number(journal_stream.substr(colon + 1), inode))
    return false;
  struct stat st {};
  if (fstat(fd, &st) != 0) return false;
  return static_cast<std::uint64_t>(st.st_dev) == device &&
         static_cast<std::uint64_t>(st.st_ino) == inode;
}

bool stderrIsJournal() noexcept {
  const char* value = std::getenv("JOURNAL_STREAM");
  return value != nullptr && journalStreamMatches(value, 2);
}

LogDestination setUpLogging(const LogOptions& options) {
  if (options.queue_capacity == 0)
    throw std::invalid_argument("log queue capacity must be at least 1 message");
  const LogDestination destination = options.destination != LogDestination::kAuto
                                         ? options.destination
                                     : stderrIsJournal() ? LogDestination::kJournal
                                                         : LogDestination::kStderr;
  auto sink = std::make_shared<FlushCountingSink>(destinationSink(destination, options.identifier));
  // One worker thread: messages are written in the order they were queued.
  std::shared_ptr<spdlog::details::thread_pool> pool;
  try {
    pool = std::make_shared<spdlog::details::thread_pool>(options.queue_capacity, 1);
  } catch (const std::system_error& e) {  // strerror alone would not say which call
    throw std::runtime_error("cannot start the log's thread: " +
                             hal::describeErrno("pthread_create", e.code().value()));
  }
  auto logger = std::make_shared<spdlog::async_logger>(
      options.identifier, sink, pool, spdlog::async_overflow_policy::overrun_oldest);
  logger->set_level(spdlogLevel(options.level));

  std::shared_ptr<spdlog::details::thread_pool> old_pool;
  std::shared_ptr<spdlog::async_logger> old_logger;
  {
    LoggingState& s = state();
    const std::lock_guard lock(s.mutex);
    old_pool = std::exchange(s.pool, pool);
    old_logger = std::exchange(s.logger, logger);
    s.sink = sink;
    spdlog::set_default_logger(logger);
    if (old_pool) s.dropped_by_earlier_pools += old_pool->overrun_counter();
  }
  // The old pool's destructor writes out what it still holds, then joins its worker; only then
  // may the old logger (and its sink) go, as in shutdownLogging().
  old_pool.reset();
  old_logger.reset();
  return destination;
}

std::uint64_t droppedLogMessages() noexcept {
  LoggingState& s = state();
  const std::lock_guard lock(s.mutex);
  return s.dropped_by_earlier_pools + (s.pool ? s.pool->overrun_counter() : 0);
}

bool flushLogging(int timeout_ms) {
  std::shared_ptr<spdlog::async_logger> logger;
  std::shared_ptr<FlushCountingSink> sink;
  {
    LoggingState& s = state();
    const std::lock_guard lock(s.mutex);
    logger = s.logger;
    sink = s.sink;
  }
  if (!logger) return true;
  const std::uint64_t before = sink->flushes();
  logger->flush();  // queued behind every message logged so far
  return sink->waitForFlushAfter(before, std::chrono::milliseconds(timeout_ms));
}

void shutdownLogging() {
  std::shared_ptr<spdlog::details::thread_pool> pool;
  std::shared_ptr<spdlog::async_logger> logger;
  {
    LoggingState& s = state();
    const std::lock_guard lock(s.mutex);
    if (!s.pool) return;
    pool = std::exchange(s.pool, nullptr);
    logger = std::exchange(s.logger, nullptr);
    s.sink.reset();
    s.dropped_by_earlier_pools += pool->overrun_counter();
    auto sink = destinationSink(LogDestination::kStderr, logger->name());
    auto sync = std::make_shared<spdlog::logger>(logger->name(), std::move(sink));
    sync->set_level(logger->level());
    spdlog::set_default_logger(std::move(sync));
  }
  // The pool first: it writes out what it holds and joins its thread, which used the logger and
  // its sink until then. The other way round the logger was destroyed with the worker still
  // running — ThreadSanitizer reported it in walkerd's normal exit (`make tsan`).
  pool.reset();
  logger.reset();
}

}  // namespace walker::app
