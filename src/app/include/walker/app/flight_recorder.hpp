#pragma once
// The flight recorder (issue 22, docs/telemetry.md "Flight recorder"): the last seconds of
// telemetry kept where a crash cannot take them. The loop itself writes each cycle's record
// into a ring in a shared mapping of a file on tmpfs (/run/walkerd, the unit's
// RuntimeDirectory): the bytes are in the kernel's memory the moment the store retires, so a
// SIGKILL, an abort or a std::terminate of walkerd loses nothing it had written. tmpfs, not the
// disk: a shared mapping of a disk file makes the first store after each writeback a page fault
// into the file system (ext4's page_mkwrite may wait on its journal) — I/O on the loop. On tmpfs
// the pages are memory, locked by mlockall, and nothing ever faults.
//
// A power cut empties tmpfs: the housekeeping thread copies the slots written since its last
// copy to a file on the disk (daemon.flight_recorder_copy) every second with pwrite + fdatasync
// (about 80 KB/s at 100 Hz — not the whole ring each time, which would be 2.4 MB/s of flash
// wear), so a cut loses at most the last second or so. Each slot carries a CRC-32, so a slot the
// loop was writing while it was copied, or one torn by the cut, is recognised and skipped, never
// misread. A new start keeps the previous ring and copy as FILE.previous (the crash before a
// restart is not overwritten).
//
// The file ("WFR1"): a header (signature, version, field count, slot count, slot bytes, then the
// field names as visitFields() lists them, NUL-separated), then the slots. A slot: u64 sequence
// number (0: never written, or being written), the record's values as float64 in visitFields()
// order, a CRC-32 over sequence and values. The loop zeroes the sequence, writes the values,
// then the sequence and the CRC: a slot caught mid-write is either old-and-intact or rejected.
//
// The loop's record() is a memcpy-sized store into locked memory: no system call, no
// allocation, no lock.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "walker/telemetry/telemetry_record.hpp"

namespace walker::app {

namespace wfr {
inline constexpr std::uint8_t kSignature[8] = {0x89, 'W', 'F', 'R', '\r', '\n', 0x1A, '\n'};
inline constexpr std::uint32_t kVersion = 1;
inline constexpr std::size_t kHeaderBytes = 4096;  // fixed part + names, padded to a page
}  // namespace wfr

class FlightRecorder {
 public:
  /// Creates `path` for `slots` records (an existing one becomes path.previous) and maps it;
  /// `copy` ("" = none) is the disk file persist() writes (its old one: copy.previous). Throws
  /// std::runtime_error naming the path and the call that failed.
  FlightRecorder(const std::string& path, std::size_t slots, const std::string& copy = {});
  ~FlightRecorder();
  FlightRecorder(const FlightRecorder&) = delete;
  FlightRecorder& operator=(const FlightRecorder&) = delete;

  /// The loop: the next slot gets `r` (see above). Wait-free, allocation-free.
  void record(const telemetry::TelemetryRecord& r) noexcept;
  /// Housekeeping: the ring to the copy, pwrite + fdatasync — what a power cut after this
  /// returns cannot take. "" or why (nothing to do without a copy).
  std::string persist() noexcept;

  const std::string& path() const noexcept { return path_; }
  std::size_t slots() const noexcept { return slots_; }
  std::uint64_t recorded() const noexcept { return next_.load(std::memory_order_acquire) - 1; }

 private:
  std::string path_;
  std::size_t slots_ = 0;
  std::size_t fields_ = 0;
  std::size_t slot_bytes_ = 0;
  std::size_t map_bytes_ = 0;
  std::uint8_t* map_ = nullptr;
  std::string copy_path_;
  int copy_fd_ = -1;
  // Written by the loop only (release after each record); persist() reads it to copy only the
  // slots written since the last copy.
  std::atomic<std::uint64_t> next_{1};
  std::uint64_t persisted_ = 0;  // the copy holds the records up to this sequence number
  bool header_persisted_ = false;
};

/// What a flight-recorder file held: the intact records oldest first, and what was skipped.
struct FlightRecording {
  std::vector<std::string> names;
  std::vector<double> values;  // records × names.size(), row-major, by sequence number
  std::size_t records = 0;
  std::size_t empty_slots = 0;  // never written (a recorder that ran shorter than its ring)
  std::size_t torn_slots = 0;   // CRC mismatch: being written when the process died, or a cut
  std::uint64_t first_sequence = 0, last_sequence = 0;
};

/// True when `path` starts with the flight recorder's signature.
bool isFlightRecorderFile(const std::string& path);
/// Reads the file. Throws std::runtime_error naming the file and what is wrong (not a flight
/// recorder, a version from the future, a header that does not add up, a short file).
FlightRecording readFlightRecorder(const std::string& path);

}  // namespace walker::app
