// The configuration loader (src/app/config_reader.cpp, walker_config.cpp): TOML text →
// WalkerConfig through the configuration table, as walkerd --config reads it.
// Checked: any text gives a WalkerConfig or a ConfigError — nothing else escapes (no
// toml::parse_error, std::out_of_range, bad_alloc...) — whose message and every listed
// problem are non-empty; an accepted configuration's prescribed path can be built (makePath;
// not for path.kind = "csv", which reads a file).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_check.hpp"
#include "walker/app/walker_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace walker::app;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const toml::table root = parseToml(text, "<fuzz>");
    const WalkerConfig c = readConfig(root, "<fuzz>");
    if (c.path.kind != "csv") FUZZ_CHECK(makePath(c.path) != nullptr);
  } catch (const ConfigError& e) {
    FUZZ_CHECK(e.what()[0] != '\0');
    for (const std::string& problem : e.problems())
      FUZZ_CHECK(!problem.empty());
  }
  return 0;
}
