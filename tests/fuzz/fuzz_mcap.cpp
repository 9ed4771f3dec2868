// MCAP recordings (src/app/mcap_reader.cpp, mcap_recording.cpp: what `walkerctl telemetry` and
// `walkerctl report` do with a file's bytes) on arbitrary files. The input is taken as the file
// after the MCAP magic, so the fuzzer works on records from the first byte; a chunk with CRC 0
// (the spec's "not computed") and no compression lets it reach the records inside chunks.
// Checked: not-MCAP is refused by name, anything else is read without a crash up to a stated
// offset inside the file; a chunk is used whole or not at all; every decoded cycle has its
// schema's number of values; every schema mismatch names its channel.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "fuzz_check.hpp"
#include "walker/app/mcap_reader.hpp"

namespace {

using namespace walker::app;

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

void check(std::span<const std::uint8_t> bytes) {
  McapFile f;
  try {
    f = parseMcap(bytes, "fuzz.mcap");
  } catch (const McapFormatError& e) {
    FUZZ_CHECK(std::string(e.what()).find("fuzz.mcap") == 0);
    return;
  }
  FUZZ_CHECK(f.bytes == bytes.size());
  FUZZ_CHECK(f.complete || f.problem.has_value());
  if (f.problem) {
    FUZZ_CHECK(f.problem->offset <= bytes.size());
    FUZZ_CHECK(!f.problem->what.empty());
  }
  const std::size_t messages = f.messages.size();
  const Recording rec = decodeRecording(std::move(f));
  FUZZ_CHECK(rec.cycle_values.size() == rec.cycles * rec.cycle_fields.size());
  FUZZ_CHECK(rec.imu.size() == rec.imu_seq.size());
  FUZZ_CHECK(rec.cycles + rec.imu.size() + rec.events.size() + rec.commands.size() +
                 rec.reloads.size() + rec.marks.size() + rec.file.messages.size() <=
             messages);
  for (const std::string& e : rec.schema_errors)
    FUZZ_CHECK(e.rfind("channel ", 0) == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  check({data, size});  // as it is: mostly "not an MCAP recording"
  std::vector<std::uint8_t> file(std::begin(kMagic), std::end(kMagic));
  file.insert(file.end(), data, data + size);
  check(file);
  return 0;
}
