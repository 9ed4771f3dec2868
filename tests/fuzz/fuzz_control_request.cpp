// The control socket's request parser (src/app/control_protocol.cpp, parseControlRequest) on
// arbitrary lines, and the error reply built from what it says.
// Checked: a line is a request or an error with a non-empty message; a request is a known
// command (an injection with its cycles in range) whose own text parses back to it (and with a
// trailing CR, in upper case, with extra blanks); a line with a byte outside printable ASCII and
// tab, or too long, is never a request; the error reply is one line of JSON,
// {"ok":false,"error":<the message>,"malformed":true}.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "fuzz_check.hpp"
#include "walker/app/control_protocol.hpp"

namespace {

using namespace walker::app;

bool printable(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  for (const char c : line)
    if (c != '\t' && (c < 0x20 || c > 0x7E)) return false;
  return true;
}

void parsesTo(const std::string& line, const ControlRequest& request) {
  std::string error;
  const auto r = parseControlRequest(line, error);
  FUZZ_CHECK(r.has_value() && r->command == request.command && r->cycles == request.cycles);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  std::string error;
  const auto request = parseControlRequest(line, error);
  if (request) {
    FUZZ_CHECK(size < kMaxControlLineBytes && printable(line));
    const ControlCommand c = request->command;
    FUZZ_CHECK(static_cast<std::size_t>(c) < kControlCommandCount);
    FUZZ_CHECK(std::string(toString(c)) != "unknown");
    FUZZ_CHECK(takesCycles(c) ? request->cycles >= 1 && request->cycles <= kMaxInjectedCycles
                              : request->cycles == 0);
    const std::string text = requestLine(*request);
    parsesTo(text, *request);
    parsesTo(" \t" + text + "\r", *request);
    std::string upper = text;
    for (char& ch : upper)
      if (ch >= 'a' && ch <= 'z') ch = static_cast<char>(ch - 'a' + 'A');
    parsesTo(upper, *request);
    (void)movesTheRobot(c);
    return 0;
  }
  FUZZ_CHECK(!error.empty());
  const std::string reply = controlErrorReply(error, true);
  FUZZ_CHECK(reply.find('\n') == std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(reply);  // throws (and aborts) if not JSON
  FUZZ_CHECK(j.size() == 3 && j.at("ok") == false && j.at("malformed") == true);
  // The message quotes only printable ASCII from the line: it comes back unchanged.
  FUZZ_CHECK(j.at("error").get<std::string>() == error);
  return 0;
}
