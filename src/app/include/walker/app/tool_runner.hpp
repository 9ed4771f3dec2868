#pragma once
// The project's Python tools (plots) run from the C++ commands: Debian's /usr/bin/python3 (it
// sees python3-matplotlib; a pyenv python3 first on PATH does not), the script from the source
// tree's tools/ (WALKER_TOOLS_DIR overrides).
#include <string>
#include <vector>

namespace walker::app {

/// Runs tools/`script` with `args` and waits; returns its exit status (1 if it died). Throws
/// std::runtime_error when it cannot be started.
int runTool(const std::string& script, const std::vector<std::string>& args);

}  // namespace walker::app
