// The control socket's request parser: every command in every spelling the protocol allows,
// and every kind of bad line refused with a message naming the byte, the word or the length.
#include "walker/app/control_protocol.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string>

#include <nlohmann/json.hpp>

namespace walker::app {
namespace {

std::string errorOf(std::string_view line) {
  std::string error;
  const auto request = parseControlRequest(line, error);
  EXPECT_FALSE(request) << "\"" << line << "\" parsed as " << toString(request->command);
  return error;
}

ControlCommand commandOf(std::string_view line) {
  std::string error;
  const auto request = parseControlRequest(line, error);
  EXPECT_TRUE(request) << "\"" << line << "\": " << error;
  return request ? request->command : ControlCommand::kPing;
}

/// The request's words, lower case, joined by one space (the trailing '\r' dropped).
std::string normalized(std::string line) {
  if (!line.empty() && line.back() == '\r') line.pop_back();
  std::string out, word;
  line += ' ';
  for (const char c : line) {
    if (c == ' ' || c == '\t') {
      if (!word.empty()) out += (out.empty() ? "" : " ") + word;
      word.clear();
    } else {
      word += static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
    }
  }
  return out;
}

struct Spelling {
  const char* line;
  ControlCommand command;
  bool moves;
};

TEST(ControlProtocol, EveryCommandParsesAndSaysWhetherItMovesTheWalker) {
  const Spelling all[] = {
      {"status", ControlCommand::kStatus, false},
      {"mode track", ControlCommand::kModeTrack, true},
      {"mode active", ControlCommand::kModeActive, true},
      {"mode stop", ControlCommand::kModeStop, false},
      {"arm", ControlCommand::kArm, true},
      {"disarm", ControlCommand::kDisarm, false},
      {"reset-fault", ControlCommand::kResetFault, true},
      {"telemetry", ControlCommand::kTelemetry, false},
      {"ping", ControlCommand::kPing, false},
      {"inject qp-failure 3", ControlCommand::kInjectQpFailure, true},
      {"inject overrun 5", ControlCommand::kInjectOverrun, true},
      {"mark fall", ControlCommand::kMarkFall, false},
      {"mark near-fall 12.500000", ControlCommand::kMarkNearFall, false},
      {"mark no-fall", ControlCommand::kMarkNoFall, false},
  };
  static_assert(std::size(all) == kControlCommandCount);
  for (const auto& s : all) {
    std::string error;
    const auto r = parseControlRequest(s.line, error);
    ASSERT_TRUE(r.has_value()) << s.line << ": " << error;
    EXPECT_EQ(r->command, s.command) << s.line;
    EXPECT_EQ(requestLine(*r), s.line);
    EXPECT_EQ(movesTheRobot(s.command), s.moves) << s.line;
  }
}

TEST(ControlProtocol, AnInjectionCarriesItsCyclesFromOneToTheMaximum) {
  std::string error;
  const auto one = parseControlRequest("Inject QP-Failure 1", error);
  ASSERT_TRUE(one.has_value()) << error;
  EXPECT_EQ(one->command, ControlCommand::kInjectQpFailure);
  EXPECT_EQ(one->cycles, 1u);
  const auto most = parseControlRequest("inject overrun\t1000\r", error);
  ASSERT_TRUE(most.has_value()) << error;
  EXPECT_EQ(most->command, ControlCommand::kInjectOverrun);
  EXPECT_EQ(most->cycles, kMaxInjectedCycles);
  EXPECT_EQ(parseControlRequest("status", error)->cycles, 0u);
}

TEST(ControlProtocol, AMarkCarriesItsLabelAndAnOptionalTime) {
  std::string error;
  const auto now = parseControlRequest("MARK Fall", error);
  ASSERT_TRUE(now.has_value()) << error;
  EXPECT_EQ(now->command, ControlCommand::kMarkFall);
  EXPECT_LT(now->at_s, 0.0);  // the mark's own time
  EXPECT_STREQ(markLabel(now->command), "fall");
  const auto at = parseControlRequest("mark no-fall 0.25", error);
  ASSERT_TRUE(at.has_value()) << error;
  EXPECT_DOUBLE_EQ(at->at_s, 0.25);
  EXPECT_STREQ(markLabel(at->command), "no-fall");
  EXPECT_TRUE(isMark(ControlCommand::kMarkNearFall));
  EXPECT_FALSE(isMark(ControlCommand::kArm));
}

TEST(ControlProtocol, AMarkNeedsAKnownLabelAndAPlainTime) {
  EXPECT_EQ(errorOf("mark"), "\"mark\" needs fall, near-fall or no-fall");
  EXPECT_EQ(errorOf("mark trip"), "unknown mark \"trip\" (expected fall, near-fall or no-fall)");
  EXPECT_EQ(errorOf("mark fall 1 2"), "\"mark fall\" takes at most one time, got 2 arguments");
  for (const char* bad : {"mark fall -1", "mark fall 1e3", "mark fall nan", "mark fall inf",
                          "mark fall 1.2.3", "mark fall ."})
    EXPECT_NE(errorOf(bad).find("the time must be seconds on the recording's clock"),
              std::string::npos)
        << bad;
}

TEST(ControlProtocol, AnInjectionNeedsAKnownKindAndOneNumberInRange) {
  EXPECT_EQ(errorOf("inject"), "\"inject\" needs qp-failure N or overrun N");
  EXPECT_EQ(errorOf("inject brakes 3"),
            "unknown injection \"brakes\" (expected qp-failure or overrun)");
  EXPECT_EQ(errorOf("inject overrun"),
            "\"inject overrun\" takes one number of cycles, got 0 "
            "arguments");
  EXPECT_EQ(errorOf("inject overrun 3 4"),
            "\"inject overrun\" takes one number of cycles, got 2 arguments");
  const char* out_of_range =
      "\"inject qp-failure\": the cycles must be a whole number from 1 to 1000";
  EXPECT_EQ(errorOf("inject qp-failure 0").rfind(out_of_range, 0), 0u);
  EXPECT_EQ(errorOf("inject qp-failure 1001").rfind(out_of_range, 0), 0u);
  EXPECT_EQ(errorOf("inject qp-failure -1").rfind(out_of_range, 0), 0u);
  EXPECT_EQ(errorOf("inject qp-failure 2.5").rfind(out_of_range, 0), 0u);
  EXPECT_EQ(errorOf("inject qp-failure 99999999999").rfind(out_of_range, 0), 0u);
}

TEST(ControlProtocol, CaseAndBlanksAroundAndBetweenWordsDoNotMatter) {
  EXPECT_EQ(commandOf("STATUS"), ControlCommand::kStatus);
  EXPECT_EQ(commandOf("Mode Track"), ControlCommand::kModeTrack);
  EXPECT_EQ(commandOf("MODE ACTIVE"), ControlCommand::kModeActive);
  EXPECT_EQ(commandOf("  mode \t\t stop  "), ControlCommand::kModeStop);
  EXPECT_EQ(commandOf("\tarm"), ControlCommand::kArm);
  EXPECT_EQ(commandOf("Reset-Fault "), ControlCommand::kResetFault);
  // A terminal's "\r\n": the '\r' is part of the line the server hands over.
  EXPECT_EQ(commandOf("ping\r"), ControlCommand::kPing);
  EXPECT_EQ(commandOf("mode track \r"), ControlCommand::kModeTrack);
}

TEST(ControlProtocol, AnEmptyOrBlankLineIsRefused) {
  EXPECT_NE(errorOf("").find("empty request (expected status, mode track|active|stop"),
            std::string::npos);
  EXPECT_NE(errorOf("  \t ").find("empty request"), std::string::npos);
  EXPECT_NE(errorOf("\r").find("empty request"), std::string::npos);
}

TEST(ControlProtocol, AnUnknownWordIsNamedWithWhatIsExpected) {
  EXPECT_EQ(errorOf("jump"),
            "unknown request \"jump\" (expected status, mode track|active|stop, arm, disarm, "
            "reset-fault, telemetry, ping, inject qp-failure|overrun N, mark "
            "fall|near-fall|no-fall [T])");
  EXPECT_EQ(errorOf("reset fault").substr(0, 25), "unknown request \"reset\" (");
  EXPECT_EQ(errorOf("statu").substr(0, 23), "unknown request \"statu\"");
}

TEST(ControlProtocol, ModeNeedsExactlyOneKnownArgument) {
  EXPECT_EQ(errorOf("mode"), "\"mode\" needs one of track, active or stop");
  EXPECT_EQ(errorOf("mode fly"), "unknown mode \"fly\" (expected track, active or stop)");
  EXPECT_EQ(errorOf("mode track now"), "\"mode\" takes one argument, got 2");
}

TEST(ControlProtocol, CommandsWithoutArgumentsRefuseOne) {
  EXPECT_EQ(errorOf("status now"), "\"status\" takes no argument, got \"now\"");
  EXPECT_EQ(errorOf("ARM please"), "\"arm\" takes no argument, got \"please\"");
  EXPECT_EQ(errorOf("reset-fault all"), "\"reset-fault\" takes no argument, got \"all\"");
}

TEST(ControlProtocol, NonAsciiAndControlBytesAreNamedWithTheirOffset) {
  EXPECT_EQ(errorOf("stat\xC3\xBCs"), "byte 0xC3 at offset 4 is not printable ASCII");
  EXPECT_EQ(errorOf("\x1b[A"), "byte 0x1B at offset 0 is not printable ASCII");
  EXPECT_EQ(errorOf("ping\x7F"), "byte 0x7F at offset 4 is not printable ASCII");
  // A '\r' is tolerated only as the last byte.
  EXPECT_EQ(errorOf("sta\rtus"), "byte 0x0D at offset 3 is not printable ASCII");
  EXPECT_EQ(errorOf("ping\r\r"), "byte 0x0D at offset 4 is not printable ASCII");
}

TEST(ControlProtocol, AnEmbeddedNulIsRefusedNotTruncatedAt) {
  using namespace std::string_view_literals;
  EXPECT_EQ(errorOf("sta\0tus"sv), "byte 0x00 at offset 3 is not printable ASCII");
  // "arm\0anything" must not be read as "arm".
  EXPECT_EQ(errorOf("arm\0 junk"sv), "byte 0x00 at offset 3 is not printable ASCII");
  EXPECT_EQ(errorOf("\0"sv), "byte 0x00 at offset 0 is not printable ASCII");
}

TEST(ControlProtocol, ALineOf255BytesIsTheLongestAccepted) {
  const std::string longest = "status" + std::string(kMaxControlLineBytes - 1 - 6, ' ');
  ASSERT_EQ(longest.size(), 255u);
  EXPECT_EQ(commandOf(longest), ControlCommand::kStatus);
  EXPECT_EQ(errorOf(longest + " "),
            "request of 256 bytes is too long (at most 255 before the newline)");
  EXPECT_EQ(errorOf(std::string(10000, 'a')),
            "request of 10000 bytes is too long (at most 255 before the newline)");
}

TEST(ControlProtocol, ErrorRepliesAreOneLineOfJsonWithOkFirst) {
  const std::string reply = controlErrorReply("unknown mode \"fly\"\nsecond line \\ end", true);
  EXPECT_EQ(reply.find('\n'), std::string::npos);
  EXPECT_EQ(reply.rfind("{\"ok\":false,\"error\":", 0), 0u) << reply;
  const auto parsed = nlohmann::json::parse(reply);
  EXPECT_EQ(parsed["ok"], false);
  EXPECT_EQ(parsed["error"], "unknown mode \"fly\"\nsecond line \\ end");
  EXPECT_EQ(parsed["malformed"], true);
  EXPECT_FALSE(nlohmann::json::parse(controlErrorReply("refused")).contains("malformed"));
  // Invalid UTF-8 in a message is replaced, never thrown on.
  EXPECT_NO_THROW(nlohmann::json::parse(controlErrorReply("bad \xFF byte")));
  EXPECT_EQ(controlOkReply(), R"({"ok":true})");
}

TEST(ControlProtocol, RandomLinesEitherParseToACommandOrExplainWhyNot) {
  // A seeded fuzz round: bytes biased towards the protocol's own characters.
  std::mt19937 rng(20240611);
  const std::string alphabet = "statusmodetrackivpngrf- \t\r\n\x01\x80\xFF\0MODESTOP";
  std::uniform_int_distribution<std::size_t> length(0, 300), pick(0, alphabet.size() - 1);
  std::size_t parsed = 0;
  for (int i = 0; i < 20000; ++i) {
    std::string line(length(rng), ' ');
    for (char& c : line)
      c = alphabet[pick(rng)];
    if (i % 7 == 0) line = "mode " + line.substr(0, 6);                // reach the argument checks
    if (i % 11 == 0) line = "  Mode\t StoP " + line.substr(0, i % 3);  // and the accepted
    if (i % 13 == 0) line = "inject overrun " + std::to_string(i % 1200) + line.substr(0, i % 2);
    std::string error;
    const auto request = parseControlRequest(line, error);
    if (request) {
      ++parsed;
      EXPECT_LT(line.size(), kMaxControlLineBytes);
      EXPECT_EQ(normalized(line), requestLine(*request)) << "\"" << line << "\"";
    } else {
      EXPECT_FALSE(error.empty()) << "no reason for refusing \"" << line << "\"";
    }
  }
  EXPECT_GT(parsed, 0u);
  EXPECT_LT(parsed, 20000u);
}

}  // namespace
}  // namespace walker::app
