// app::setUpLogging: level filtering on the real stderr, the journald decision from a faked
// $JOURNAL_STREAM, journald's native protocol with each message's priority (a private journal
// socket in a child's own mount namespace), and a flood from four threads into a stalled
// destination that never blocks a caller, with every message either written whole or counted
// as dropped.
#include "walker/app/logging.hpp"

#include <fcntl.h>
#include <sched.h>
#include <sys/mount.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace walker::app {
namespace {

/// Points fd 2 (and so spdlog's stderr sink) at `fd` until destroyed.
class StderrRedirect {
 public:
  explicit StderrRedirect(int fd) : saved_(dup(2)) { dup2(fd, 2); }
  ~StderrRedirect() { restore(); }
  StderrRedirect(const StderrRedirect&) = delete;
  StderrRedirect& operator=(const StderrRedirect&) = delete;
  void restore() {
    if (saved_ < 0) return;
    dup2(saved_, 2);
    close(saved_);
    saved_ = -1;
  }

 private:
  int saved_;
};

std::string deviceAndInode(int fd) {
  struct stat st {};
  fstat(fd, &st);
  return std::to_string(static_cast<std::uint64_t>(st.st_dev)) + ":" +
         std::to_string(static_cast<std::uint64_t>(st.st_ino));
}

LogOptions toStderr(LogLevel level) {
  LogOptions o;
  o.level = level;
  o.destination = LogDestination::kStderr;
  return o;
}

TEST(Logging, LevelNamesParseAndABadOneIsNamed) {
  EXPECT_EQ(parseLogLevel("trace"), LogLevel::kTrace);
  EXPECT_EQ(parseLogLevel("debug"), LogLevel::kDebug);
  EXPECT_EQ(parseLogLevel("info"), LogLevel::kInfo);
  EXPECT_EQ(parseLogLevel("warn"), LogLevel::kWarn);
  EXPECT_EQ(parseLogLevel("warning"), LogLevel::kWarn);
  EXPECT_EQ(parseLogLevel("error"), LogLevel::kError);
  EXPECT_STREQ(toString(LogLevel::kWarn), "warn");
  try {
    parseLogLevel("verbose");
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "log level \"verbose\": expected trace, debug, info, warn or error");
  }
  LogOptions o = toStderr(LogLevel::kInfo);
  o.queue_capacity = 0;
  EXPECT_THROW(setUpLogging(o), std::invalid_argument);
}

TEST(Logging, TheJournalIsChosenOnlyWhenJournalStreamNamesTheStderrWeHave) {
  const std::string path = ::testing::TempDir() + "/journal_stream_probe";
  const int fd = open(path.c_str(), O_CREAT | O_RDWR | O_TRUNC | O_CLOEXEC, 0600);
  ASSERT_GE(fd, 0);
  const std::string id = deviceAndInode(fd);
  EXPECT_TRUE(journalStreamMatches(id, fd));
  const std::string device = id.substr(0, id.find(':'));
  const std::string inode = id.substr(id.find(':') + 1);
  EXPECT_FALSE(journalStreamMatches(device + ":" + std::to_string(std::stoull(inode) + 1), fd));
  const std::vector<std::string> malformed = {
      "",        ":",      device,   device + ":", ":" + inode,
      id + ":1", id + "x", "x" + id, "-" + id,     device + ": " + inode};
  for (const std::string& bad : malformed)
    EXPECT_FALSE(journalStreamMatches(bad, fd)) << '"' << bad << '"';
  EXPECT_FALSE(journalStreamMatches(id, -1));

  {
    // systemd connected our stderr to the journal: fake it by naming what fd 2 is now.
    const StderrRedirect redirect(fd);
    setenv("JOURNAL_STREAM", deviceAndInode(2).c_str(), 1);
    EXPECT_TRUE(stderrIsJournal());
    EXPECT_EQ(setUpLogging(LogOptions{}), LogDestination::kJournal);
    // A child of the service whose stderr went elsewhere inherits the variable, not the stream.
    setenv("JOURNAL_STREAM", (device + ":" + std::to_string(std::stoull(inode) + 1)).c_str(), 1);
    EXPECT_FALSE(stderrIsJournal());
    EXPECT_EQ(setUpLogging(LogOptions{}), LogDestination::kStderr);
    unsetenv("JOURNAL_STREAM");
    EXPECT_FALSE(stderrIsJournal());
    EXPECT_EQ(setUpLogging(LogOptions{}), LogDestination::kStderr);
  }
  close(fd);
}

std::string logAndCapture(LogLevel level) {
  const std::string path = ::testing::TempDir() + "/log_capture.txt";
  const int fd = open(path.c_str(), O_CREAT | O_WRONLY | O_TRUNC | O_CLOEXEC, 0600);
  {
    StderrRedirect redirect(fd);
    setUpLogging(toStderr(level));
    spdlog::trace("a trace line");
    spdlog::debug("a debug line");
    spdlog::info("an info line");
    spdlog::warn("a warning line");
    spdlog::error("an error line {}", 42);
    EXPECT_TRUE(flushLogging());
    redirect.restore();
  }
  close(fd);
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(Logging, MessagesBelowTheLevelAreFilteredOut) {
  const std::string warn = logAndCapture(LogLevel::kWarn);
  EXPECT_EQ(warn.find("info line"), std::string::npos) << warn;
  EXPECT_EQ(warn.find("debug line"), std::string::npos) << warn;
  EXPECT_NE(warn.find("walkerd[" + std::to_string(getpid()) + "] warning: a warning line\n"),
            std::string::npos)
      << warn;
  EXPECT_NE(warn.find("] error: an error line 42\n"), std::string::npos) << warn;

  const std::string trace = logAndCapture(LogLevel::kTrace);
  for (const char* line : {"a trace line", "a debug line", "an info line", "a warning line"})
    EXPECT_NE(trace.find(line), std::string::npos) << line;
  const std::string error = logAndCapture(LogLevel::kError);
  EXPECT_EQ(error.find("a warning line"), std::string::npos);
  EXPECT_NE(error.find("an error line 42"), std::string::npos);
  setUpLogging(toStderr(LogLevel::kInfo));
}

TEST(Logging, AFloodIntoAStalledDestinationNeverBlocksAndCountsEveryDrop) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  constexpr int kThreads = 4;
  constexpr int kPerThread = 25000;
  const std::uint64_t dropped_before = droppedLogMessages();
  StderrRedirect redirect(fds[1]);
  close(fds[1]);  // fd 2 is now the pipe's only write end
  LogOptions o = toStderr(LogLevel::kInfo);
  o.queue_capacity = 64;
  setUpLogging(o);

  // Nobody reads the pipe yet: once its 64 KiB are full the writer thread is stuck in write(2)
  // and the queue fills. A log call that waited for space would never return.
  std::mutex m;
  std::condition_variable cv;
  int finished = 0;
  std::vector<std::thread> flood;
  for (int t = 0; t < kThreads; ++t)
    flood.emplace_back([&, t] {
      for (int i = 0; i < kPerThread; ++i)
        spdlog::info("flood thread={} i={} padding-padding-padding", t, i);
      const std::lock_guard lock(m);
      ++finished;
      cv.notify_all();
    });
  bool all_returned = false;
  {
    std::unique_lock lock(m);
    // Only a failure waits this long; a passing run never depends on the time.
    all_returned =
        cv.wait_for(lock, std::chrono::seconds(120), [&] { return finished == kThreads; });
  }
  std::string text;
  std::thread drain([&] {
    char buf[65536];
    ssize_t n = 0;
    while ((n = read(fds[0], buf, sizeof buf)) > 0)
      text.append(buf, static_cast<std::size_t>(n));
  });
  for (auto& t : flood)
    t.join();
  EXPECT_TRUE(all_returned) << "log calls blocked while the destination was stalled";
  EXPECT_TRUE(flushLogging(60000));
  const std::uint64_t dropped = droppedLogMessages() - dropped_before;
  setUpLogging(toStderr(LogLevel::kInfo));  // the pipe's last writer goes with the old logger
  redirect.restore();
  drain.join();
  close(fds[0]);

  std::istringstream lines(text);
  std::string line;
  std::uint64_t written = 0;
  std::uint64_t malformed = 0;
  const std::string who = " walkerd[" + std::to_string(getpid()) + "] info: flood thread=";
  const std::string tail = " padding-padding-padding";
  while (std::getline(lines, line)) {
    ++written;
    const bool whole = line.find(who) != std::string::npos && line.size() > tail.size() &&
                       line.compare(line.size() - tail.size(), tail.size(), tail) == 0 &&
                       line.find(who, line.find(who) + 1) == std::string::npos;
    malformed += whole ? 0 : 1;
  }
  RecordProperty("written", std::to_string(written));
  RecordProperty("dropped", std::to_string(dropped));
  EXPECT_EQ(malformed, 0u);  // four threads at once, every line whole
  EXPECT_EQ(written + dropped, std::uint64_t{kThreads} * kPerThread);
  // The stalled pipe holds ~1000 lines and the queue 64: nearly everything was dropped.
  EXPECT_GT(dropped, std::uint64_t{kThreads} * kPerThread / 2);
}

/// What a child printed as key=value lines, after `body` ran in it.
std::string inChild(const std::function<std::string()>& body) {
  int fds[2];
  if (pipe(fds) != 0) return "pipe failed";
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    const std::string out = body();
    const ssize_t n = write(fds[1], out.data(), out.size());
    _exit(n == static_cast<ssize_t>(out.size()) ? 0 : 1);
  }
  close(fds[1]);
  std::string text;
  char buf[4096];
  ssize_t n = 0;
  while ((n = read(fds[0], buf, sizeof buf)) > 0)
    text.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return text;
}

TEST(Logging, TheJournalReceivesEachMessageWithItsPriorityAndIdentifier) {
  // journald's socket path is fixed (/run/systemd/journal/socket): a child gets its own mount
  // namespace with a private /run/systemd, and listens there as journald would.
  shutdownLogging();  // no logging thread in this process that the forked child would lack
  const std::string result = inChild([] {
    if (unshare(CLONE_NEWNS) != 0 ||
        mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0)
      return std::string("skip=no private mount namespace: ") + std::strerror(errno);
    mkdir("/run/systemd", 0755);
    if (mount("tmpfs", "/run/systemd", "tmpfs", 0, "size=1m") != 0)
      return std::string("skip=cannot mount a tmpfs on /run/systemd: ") + std::strerror(errno);
    mkdir("/run/systemd/journal", 0755);
    const int sock = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strcpy(addr.sun_path, "/run/systemd/journal/socket");
    if (bind(sock, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0)
      return std::string("skip=cannot bind the journal socket: ") + std::strerror(errno);
    LogOptions o;
    o.destination = LogDestination::kJournal;
    o.level = LogLevel::kInfo;
    setUpLogging(o);
    spdlog::error("boom {}", 7);
    spdlog::warn("careful");
    spdlog::info("fine");
    spdlog::debug("filtered out");
    flushLogging();
    std::string out;
    char buf[65536];
    ssize_t n = 0;
    while ((n = recv(sock, buf, sizeof buf, MSG_DONTWAIT)) > 0) {
      out += "datagram:";
      std::string fields(buf, static_cast<std::size_t>(n));
      for (char& c : fields)
        if (c == '\n') c = '|';
      out += fields + "\n";
    }
    return out;
  });
  if (result.rfind("skip=", 0) == 0) GTEST_SKIP() << result;
  std::vector<std::string> datagrams;
  std::istringstream lines(result);
  std::string line;
  while (std::getline(lines, line))
    datagrams.push_back(line);
  ASSERT_EQ(datagrams.size(), 3u) << result;
  const auto has = [](const std::string& d, const std::string& field) {
    return d.find("|" + field + "|") != std::string::npos ||
           d.rfind("datagram:" + field + "|", 0) == 0;
  };
  EXPECT_TRUE(has(datagrams[0], "MESSAGE=boom 7")) << datagrams[0];
  EXPECT_TRUE(has(datagrams[0], "PRIORITY=3")) << datagrams[0];
  EXPECT_TRUE(has(datagrams[0], "SYSLOG_IDENTIFIER=walkerd")) << datagrams[0];
  EXPECT_TRUE(has(datagrams[1], "MESSAGE=careful")) << datagrams[1];
  EXPECT_TRUE(has(datagrams[1], "PRIORITY=4")) << datagrams[1];
  EXPECT_TRUE(has(datagrams[2], "MESSAGE=fine")) << datagrams[2];
  EXPECT_TRUE(has(datagrams[2], "PRIORITY=6")) << datagrams[2];
}

}  // namespace
}  // namespace walker::app
