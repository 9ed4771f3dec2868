#include "config_error.hpp"

#include "walker/app/walker_config.hpp"

namespace walker::test {

std::string configErrorOf(const std::string& toml_text) {
  try {
    app::readConfig(app::parseToml(toml_text, "test.toml"), "test.toml");
  } catch (const app::ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

}  // namespace walker::test
