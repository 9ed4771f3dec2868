#include "walker/app/tool_runner.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cstdlib>
#include <stdexcept>

extern char** environ;  // NOLINT(readability-redundant-declaration): POSIX, for posix_spawn

namespace walker::app {

int runTool(const std::string& script, const std::vector<std::string>& args) {
  const char* env = std::getenv("WALKER_TOOLS_DIR");
  const std::string path = std::string(env != nullptr ? env : WALKER_TOOLS_DIR) + "/" + script;
  const std::string python = "/usr/bin/python3";
  std::vector<std::string> words{python, path};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  argv.reserve(words.size() + 1);
  for (auto& w : words)
    argv.push_back(w.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ) != 0)
    throw std::runtime_error("cannot start " + python + " " + path);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error("lost the plotting process");
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1;
}

}  // namespace walker::app
