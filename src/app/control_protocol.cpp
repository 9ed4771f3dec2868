#include "walker/app/control_protocol.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include <nlohmann/json.hpp>

namespace walker::app {

namespace {

struct CommandEntry {
  ControlCommand command;
  const char* text;  // lower case, words separated by one space
  bool moves;
};

constexpr std::array<CommandEntry, kControlCommandCount> kCommands = {{
    {ControlCommand::kStatus, "status", false},
    {ControlCommand::kModeTrack, "mode track", true},
    {ControlCommand::kModeActive, "mode active", true},
    {ControlCommand::kModeStop, "mode stop", false},
    {ControlCommand::kArm, "arm", true},
    {ControlCommand::kDisarm, "disarm", false},
    {ControlCommand::kResetFault, "reset-fault", true},
    {ControlCommand::kTelemetry, "telemetry", false},
    {ControlCommand::kPing, "ping", false},
    // Injected faults stop the walker (docs/daemon.md, "Fault injection"): the control group's.
    {ControlCommand::kInjectQpFailure, "inject qp-failure", true},
    {ControlCommand::kInjectOverrun, "inject overrun", true},
    // A mark changes no motion: anyone who may connect may mark (the socket is 0660).
    {ControlCommand::kMarkFall, "mark fall", false},
    {ControlCommand::kMarkNearFall, "mark near-fall", false},
    {ControlCommand::kMarkNoFall, "mark no-fall", false},
}};

constexpr const char* kExpected =
    "(expected status, mode track|active|stop, arm, disarm, reset-fault, telemetry, ping, "
    "inject qp-failure|overrun N, mark fall|near-fall|no-fall [T])";

bool isBlank(char c) noexcept {
  return c == ' ' || c == '\t';
}

char lowerCase(char c) noexcept {
  return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c;
}

std::string lowerCase(std::string_view word) {
  std::string out(word);
  for (char& c : out)
    c = lowerCase(c);
  return out;
}

std::vector<std::string_view> splitWords(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && isBlank(line[i]))
      ++i;
    const std::size_t start = i;
    while (i < line.size() && !isBlank(line[i]))
      ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

// Strings are appended step by step here: GCC 12's -Wrestrict misfires on "literal" + temporary.
std::string quoted(std::string_view word) {
  std::string out = "\"";
  out += word;
  out += '"';
  return out;
}

/// "inject KIND N" with N in 1 … kMaxInjectedCycles, or why not.
std::optional<ControlRequest> parseInjection(const std::vector<std::string_view>& words,
                                             std::string& error) {
  if (words.size() == 1) {
    error = "\"inject\" needs qp-failure N or overrun N";
    return std::nullopt;
  }
  const std::string kind = "inject " + lowerCase(words[1]);
  const CommandEntry* entry = nullptr;
  for (const auto& e : kCommands)
    if (takesCycles(e.command) && kind == e.text) entry = &e;
  if (entry == nullptr) {
    error = "unknown injection " + quoted(words[1]) + " (expected qp-failure or overrun)";
    return std::nullopt;
  }
  if (words.size() != 3) {
    error = quoted(entry->text) + " takes one number of cycles, got " +
            std::to_string(words.size() - 2) + " arguments";
    return std::nullopt;
  }
  std::uint32_t n = 0;
  const std::string_view digits = words[2];
  bool ok = !digits.empty() && digits.size() <= 4;
  for (const char c : digits) {
    ok = ok && c >= '0' && c <= '9';
    if (ok) n = n * 10 + static_cast<std::uint32_t>(c - '0');
  }
  if (!ok || n < 1 || n > kMaxInjectedCycles) {
    error = quoted(entry->text) + ": the cycles must be a whole number from 1 to " +
            std::to_string(kMaxInjectedCycles) + ", got " + quoted(words[2]);
    return std::nullopt;
  }
  return ControlRequest{entry->command, n};
}

/// "mark LABEL [T]" with T a time in seconds (>= 0), or why not.
std::optional<ControlRequest> parseMark(const std::vector<std::string_view>& words,
                                        std::string& error) {
  if (words.size() == 1) {
    error = "\"mark\" needs fall, near-fall or no-fall";
    return std::nullopt;
  }
  const std::string kind = "mark " + lowerCase(words[1]);
  const CommandEntry* entry = nullptr;
  for (const auto& e : kCommands)
    if (isMark(e.command) && kind == e.text) entry = &e;
  if (entry == nullptr) {
    error = "unknown mark " + quoted(words[1]) + " (expected fall, near-fall or no-fall)";
    return std::nullopt;
  }
  if (words.size() > 3) {
    error = quoted(entry->text) + " takes at most one time, got " +
            std::to_string(words.size() - 2) + " arguments";
    return std::nullopt;
  }
  ControlRequest r{entry->command};
  if (words.size() == 3) {
    // Digits with at most one point: no sign, exponent, inf or nan reach strtod.
    const std::string t(words[2]);
    const bool digits = !t.empty() && t.size() <= 16 &&
                        t.find_first_not_of("0123456789.") == std::string::npos &&
                        std::count(t.begin(), t.end(), '.') <= 1 && t != ".";
    if (!digits) {
      error = quoted(entry->text) + ": the time must be seconds on the recording's clock (e.g. " +
              "12.5), got " + quoted(words[2]);
      return std::nullopt;
    }
    r.at_s = std::strtod(t.c_str(), nullptr);
  }
  return r;
}

/// Why `words` (not a request) is wrong: the mode's argument, an extra argument, or the word.
std::string explainUnknown(const std::vector<std::string_view>& words) {
  const std::string first = lowerCase(words[0]);
  if (first == "mode") {
    if (words.size() == 1) return "\"mode\" needs one of track, active or stop";
    if (words.size() == 2)
      return "unknown mode " + quoted(words[1]) + " (expected track, active or stop)";
    return "\"mode\" takes one argument, got " + std::to_string(words.size() - 1);
  }
  for (const auto& entry : kCommands)
    if (!takesCycles(entry.command) && std::string_view(entry.text) == first)
      return quoted(entry.text) + " takes no argument, got " + quoted(words[1]);
  return "unknown request " + quoted(words[0]) + " " + kExpected;
}

}  // namespace

std::optional<ControlRequest> parseControlRequest(std::string_view line, std::string& error) {
  if (line.size() >= kMaxControlLineBytes) {
    error = "request of " + std::to_string(line.size()) + " bytes is too long (at most " +
            std::to_string(kMaxControlLineBytes - 1) + " before the newline)";
    return std::nullopt;
  }
  // Terminal programs (telnet, socat's crlf) end lines with "\r\n".
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  for (std::size_t i = 0; i < line.size(); ++i) {
    const auto c = static_cast<unsigned char>(line[i]);
    if (c != '\t' && (c < 0x20 || c > 0x7E)) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02X", c);
      error = std::string("byte ") + hex + " at offset " + std::to_string(i) +
              " is not printable ASCII";
      return std::nullopt;
    }
  }
  const auto words = splitWords(line);
  if (words.empty()) {
    error = std::string("empty request ") + kExpected;
    return std::nullopt;
  }
  if (lowerCase(words[0]) == "inject") return parseInjection(words, error);
  if (lowerCase(words[0]) == "mark") return parseMark(words, error);
  std::string normalized = lowerCase(words[0]);
  for (std::size_t i = 1; i < words.size(); ++i) {
    normalized += ' ';
    normalized += lowerCase(words[i]);
  }
  for (const auto& entry : kCommands)
    if (!takesCycles(entry.command) && !isMark(entry.command) &&
        std::string_view(entry.text) == normalized)
      return ControlRequest{entry.command};
  error = explainUnknown(words);
  return std::nullopt;
}

bool takesCycles(ControlCommand c) noexcept {
  return c == ControlCommand::kInjectQpFailure || c == ControlCommand::kInjectOverrun;
}

bool isMark(ControlCommand c) noexcept {
  return c == ControlCommand::kMarkFall || c == ControlCommand::kMarkNearFall ||
         c == ControlCommand::kMarkNoFall;
}

const char* markLabel(ControlCommand c) noexcept {
  switch (c) {
    case ControlCommand::kMarkFall:
      return "fall";
    case ControlCommand::kMarkNearFall:
      return "near-fall";
    case ControlCommand::kMarkNoFall:
      return "no-fall";
    default:
      return "";
  }
}

std::string requestLine(const ControlRequest& r) {
  std::string line = toString(r.command);
  if (takesCycles(r.command)) line += ' ' + std::to_string(r.cycles);
  if (isMark(r.command) && r.at_s >= 0.0) {
    char t[32];
    std::snprintf(t, sizeof t, " %.6f", r.at_s);
    line += t;
  }
  return line;
}

bool movesTheRobot(ControlCommand c) noexcept {
  for (const auto& entry : kCommands)
    if (entry.command == c) return entry.moves;
  return true;  // an unknown value is treated as the dangerous kind
}

const char* toString(ControlCommand c) noexcept {
  for (const auto& entry : kCommands)
    if (entry.command == c) return entry.text;
  return "unknown";
}

std::string controlOkReply() {
  return R"({"ok":true})";
}

std::string controlErrorReply(std::string_view message, bool malformed) {
  // ordered_json: "ok" first, as documented.
  nlohmann::ordered_json reply = {{"ok", false}, {"error", std::string(message)}};
  if (malformed) reply["malformed"] = true;
  // Messages quote what a client sent; replace rather than throw on invalid UTF-8.
  return reply.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

}  // namespace walker::app
