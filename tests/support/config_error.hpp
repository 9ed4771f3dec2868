#pragma once
// What readConfig() says of a configuration text: the ConfigError message, or "accepted".
// Shared by the configuration tests of every section.
#include <string>

namespace walker::test {

std::string configErrorOf(const std::string& toml_text);

}  // namespace walker::test
