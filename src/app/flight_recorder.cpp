#include "walker/app/flight_recorder.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "walker/app/csv_telemetry.hpp"
#include "walker/hal/io_result.hpp"
#include "walker/protocol/crc32.hpp"

namespace walker::app {

namespace {

constexpr std::size_t kFixed = 32;  // signature, version, fields, slots, slot bytes, reserved
constexpr std::size_t kSeqBytes = 8;
constexpr std::size_t kCrcBytes = 4;

std::size_t slotBytes(std::size_t fields) {
  return kSeqBytes + fields * 8 + kCrcBytes + 4;
}

void putU32(std::uint8_t* p, std::uint32_t v) {
  std::memcpy(p, &v, 4);
}
std::uint32_t getU32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  std::memcpy(&v, p, 4);
  return v;
}

std::runtime_error failure(const std::string& path, const std::string& what, int e) {
  return std::runtime_error(path + ": " + hal::describeErrno(what, e));
}

std::uint32_t slotCrc(const std::uint8_t* slot, std::size_t fields) {
  return protocol::crc32(std::span<const std::uint8_t>(slot, kSeqBytes + fields * 8));
}

/// An existing `path` becomes path.previous (one generation: the run before this one).
void keepPrevious(const std::string& path) {
  if (::access(path.c_str(), F_OK) != 0) return;
  if (::rename(path.c_str(), (path + ".previous").c_str()) != 0)
    throw failure(path, "rename to " + path + ".previous", errno);
}

}  // namespace

FlightRecorder::FlightRecorder(const std::string& path, std::size_t slots, const std::string& copy)
    : path_(path), copy_path_(copy) {
  if (slots == 0) throw std::invalid_argument(path + ": a flight recorder needs at least 1 slot");
  keepPrevious(path);
  const std::vector<std::string> names = telemetryFieldNames();
  fields_ = names.size();
  slot_bytes_ = slotBytes(fields_);
  slots_ = slots;
  map_bytes_ = wfr::kHeaderBytes + slots_ * slot_bytes_;
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0640);
  if (fd < 0) throw failure(path, "open", errno);
  if (::ftruncate(fd, static_cast<off_t>(map_bytes_)) != 0) {
    const int e = errno;
    ::close(fd);
    throw failure(path, "ftruncate", e);
  }
  // posix_fallocate: the blocks exist now, so a full disk is an error here, not a SIGBUS in
  // the loop later.
  if (const int e = ::posix_fallocate(fd, 0, static_cast<off_t>(map_bytes_)); e != 0) {
    ::close(fd);
    throw failure(path, "posix_fallocate", e);
  }
  void* m = ::mmap(nullptr, map_bytes_, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_POPULATE, fd, 0);
  const int e = errno;
  ::close(fd);  // the mapping keeps the file
  if (m == MAP_FAILED) throw failure(path, "mmap", e);
  map_ = static_cast<std::uint8_t*>(m);
  std::memset(map_, 0, map_bytes_);
  std::memcpy(map_, wfr::kSignature, 8);
  putU32(map_ + 8, wfr::kVersion);
  putU32(map_ + 12, static_cast<std::uint32_t>(fields_));
  putU32(map_ + 16, static_cast<std::uint32_t>(slots_));
  putU32(map_ + 20, static_cast<std::uint32_t>(slot_bytes_));
  std::size_t at = kFixed;
  for (const auto& n : names) {
    if (at + n.size() + 1 > wfr::kHeaderBytes) {
      ::munmap(map_, map_bytes_);
      throw std::runtime_error(path + ": the field names do not fit the header");
    }
    std::memcpy(map_ + at, n.data(), n.size());
    at += n.size() + 1;  // NUL
  }
  putU32(map_ + 24, static_cast<std::uint32_t>(at - kFixed));  // names' bytes
  if (copy.empty()) return;
  try {
    keepPrevious(copy);
  } catch (...) {
    ::munmap(map_, map_bytes_);
    throw;
  }
  copy_fd_ = ::open(copy.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0640);
  if (copy_fd_ < 0) {
    const int err = errno;
    ::munmap(map_, map_bytes_);
    throw failure(copy, "open", err);
  }
}

FlightRecorder::~FlightRecorder() {
  if (map_ != nullptr) {
    persist();
    ::munmap(map_, map_bytes_);
  }
  if (copy_fd_ >= 0) ::close(copy_fd_);
}

void FlightRecorder::record(const telemetry::TelemetryRecord& r) noexcept {
  const std::uint64_t seq = next_.load(std::memory_order_relaxed);  // this thread's own
  std::uint8_t* slot = map_ + wfr::kHeaderBytes + ((seq - 1) % slots_) * slot_bytes_;
  // Sequence 0 first: a slot caught between here and the end is "being written", not the old
  // record with half the new values.
  const std::uint64_t zero = 0;
  std::memcpy(slot, &zero, kSeqBytes);
  std::atomic_signal_fence(std::memory_order_seq_cst);
  std::size_t at = kSeqBytes;
  telemetry::visitFields(r, [&](const char*, double v) {
    std::memcpy(slot + at, &v, 8);
    at += 8;
  });
  std::atomic_signal_fence(std::memory_order_seq_cst);
  std::memcpy(slot, &seq, kSeqBytes);
  putU32(slot + kSeqBytes + fields_ * 8, slotCrc(slot, fields_));
  next_.store(seq + 1, std::memory_order_release);
}

std::string FlightRecorder::persist() noexcept {
  if (copy_fd_ < 0) return {};
  auto put = [&](std::size_t offset, std::size_t bytes) -> std::string {
    for (std::size_t done = 0; done < bytes;) {
      const ssize_t n =
          ::pwrite(copy_fd_, map_ + offset + done, bytes - done, static_cast<off_t>(offset + done));
      if (n <= 0) return copy_path_ + ": " + hal::describeErrno("pwrite", n < 0 ? errno : ENOSPC);
      done += static_cast<std::size_t>(n);
    }
    return {};
  };
  if (!header_persisted_) {  // the whole file once: header and empty slots
    if (auto e = put(0, map_bytes_); !e.empty()) return e;
    header_persisted_ = true;
  }
  // Only the slots written since the last copy (all of them when the ring went round since):
  // one or two runs of the ring. A slot the loop rewrites meanwhile fails its CRC in the copy
  // (skipped by the reader) and is copied again next time.
  const std::uint64_t newest = next_.load(std::memory_order_acquire) - 1;
  if (newest > persisted_) {
    const std::uint64_t count = std::min<std::uint64_t>(newest - persisted_, slots_);
    const std::size_t first = static_cast<std::size_t>((newest - count) % slots_);
    const std::size_t run1 = std::min<std::size_t>(static_cast<std::size_t>(count), slots_ - first);
    if (auto e = put(wfr::kHeaderBytes + first * slot_bytes_, run1 * slot_bytes_); !e.empty())
      return e;
    if (run1 < count)
      if (auto e = put(wfr::kHeaderBytes, (static_cast<std::size_t>(count) - run1) * slot_bytes_);
          !e.empty())
        return e;
    persisted_ = newest;
  }
  if (::fdatasync(copy_fd_) != 0) return copy_path_ + ": " + hal::describeErrno("fdatasync", errno);
  return {};
}

bool isFlightRecorderFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  std::uint8_t sig[8] = {};
  const bool ok = ::read(fd, sig, 8) == 8 && std::memcmp(sig, wfr::kSignature, 8) == 0;
  ::close(fd);
  return ok;
}

FlightRecording readFlightRecorder(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw failure(path, "open", errno);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    throw failure(path, "fstat", e);
  }
  std::vector<std::uint8_t> b(static_cast<std::size_t>(st.st_size));
  std::size_t got = 0;
  while (got < b.size()) {
    const ssize_t n = ::read(fd, b.data() + got, b.size() - got);
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  ::close(fd);
  auto bad = [&](const std::string& why) { return std::runtime_error(path + ": " + why); };
  if (got < wfr::kHeaderBytes || std::memcmp(b.data(), wfr::kSignature, 8) != 0)
    throw bad("not a flight-recorder file (no WFR signature)");
  if (getU32(&b[8]) != wfr::kVersion)
    throw bad("flight-recorder format version " + std::to_string(getU32(&b[8])) +
              " (this reader knows " + std::to_string(wfr::kVersion) + ")");
  FlightRecording rec;
  const std::size_t fields = getU32(&b[12]);
  const std::size_t slots = getU32(&b[16]);
  const std::size_t slot_bytes = getU32(&b[20]);
  const std::size_t name_bytes = getU32(&b[24]);
  if (fields == 0 || slot_bytes != slotBytes(fields) || kFixed + name_bytes > wfr::kHeaderBytes)
    throw bad("damaged header (fields " + std::to_string(fields) + ", slot bytes " +
              std::to_string(slot_bytes) + ")");
  if (got < wfr::kHeaderBytes + slots * slot_bytes)
    throw bad("short file: " + std::to_string(got) + " bytes for " + std::to_string(slots) +
              " slots");
  for (std::size_t at = kFixed; at < kFixed + name_bytes;) {
    const char* s = reinterpret_cast<const char*>(&b[at]);
    const std::size_t n = ::strnlen(s, kFixed + name_bytes - at);
    rec.names.emplace_back(s, n);
    at += n + 1;
  }
  if (rec.names.size() != fields) throw bad("damaged header (field names)");
  std::vector<std::pair<std::uint64_t, std::size_t>> order;  // sequence, slot
  for (std::size_t i = 0; i < slots; ++i) {
    const std::uint8_t* slot = &b[wfr::kHeaderBytes + i * slot_bytes];
    std::uint64_t seq = 0;
    std::memcpy(&seq, slot, 8);
    if (seq == 0) {
      ++rec.empty_slots;
      continue;
    }
    if (getU32(slot + kSeqBytes + fields * 8) != slotCrc(slot, fields)) {
      ++rec.torn_slots;
      continue;
    }
    order.emplace_back(seq, i);
  }
  std::sort(order.begin(), order.end());
  rec.values.resize(order.size() * fields);
  for (std::size_t k = 0; k < order.size(); ++k)
    std::memcpy(&rec.values[k * fields], &b[wfr::kHeaderBytes + order[k].second * slot_bytes + 8],
                fields * 8);
  rec.records = order.size();
  if (!order.empty()) {
    rec.first_sequence = order.front().first;
    rec.last_sequence = order.back().first;
  }
  return rec;
}

}  // namespace walker::app
