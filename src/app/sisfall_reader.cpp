#include "walker/app/sisfall_reader.hpp"

#include <archive.h>
#include <archive_entry.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <optional>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace walker::app {

namespace fs = std::filesystem;

namespace {

// The conversions of the dataset's Readme: value · (2 · range) / 2^resolution, in the order
// tools/fall/sisfall.py computes them (counts · scale, then · g or · π/180).
constexpr double kAdxl345GPerCount = 32.0 / 8192.0;
constexpr double kItg3200DpsPerCount = 4000.0 / 65536.0;
constexpr double kGravity = 9.80665;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;

bool isDigit(char c) {
  return c >= '0' && c <= '9';
}

/// "SA01", "SE15": S, A or E, two digits.
bool isSubject(std::string_view s) {
  return s.size() == 4 && s[0] == 'S' && (s[1] == 'A' || s[1] == 'E') && isDigit(s[2]) &&
         isDigit(s[3]);
}

/// The parts of a trial file name "D01_SA01_R01.txt" / "F15_SE06_R05.txt". Parsed by hand, not
/// with <regex>: GCC 12's <regex> trips its own -Wmaybe-uninitialized in the sanitizer build.
struct TrialName {
  std::string activity;  // "D01"
  std::string subject;   // "SA01"
  int trial = 0;         // 1 for R01
};
std::optional<TrialName> parseTrialName(std::string_view s) {
  // DXX_SYYY_RZZ.txt: 16 characters.
  if (s.size() != 16 || (s[0] != 'D' && s[0] != 'F') || !isDigit(s[1]) || !isDigit(s[2]) ||
      s[3] != '_' || !isSubject(s.substr(4, 4)) || s[8] != '_' || s[9] != 'R' || !isDigit(s[10]) ||
      !isDigit(s[11]) || s.substr(12) != ".txt")
    return std::nullopt;
  return TrialName{std::string(s.substr(0, 3)), std::string(s.substr(4, 4)),
                   (s[10] - '0') * 10 + (s[11] - '0')};
}

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

bool parseLine(std::string_view line, std::array<std::int32_t, 9>& out) {
  if (line.empty() || line.back() != ';') return false;
  line.remove_suffix(1);
  for (int i = 0; i < 9; ++i) {
    const auto comma = line.find(',');
    if ((comma == std::string_view::npos) != (i == 8)) return false;  // exactly 8 commas
    std::string_view f = trim(line.substr(0, comma));
    if (!f.empty() && f[0] == '+') f.remove_prefix(1);
    if (f.empty()) return false;
    const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), out[i]);
    if (ec != std::errc() || end != f.data() + f.size()) return false;
    line = comma == std::string_view::npos ? std::string_view{} : line.substr(comma + 1);
  }
  return true;
}

/// A trial from one file's bytes, or nothing (with a note) when it is not a trial file.
void makeTrial(const std::string& folder, const std::string& base, const std::string& where,
               const std::string& text, const std::function<void(SisFallTrial&&)>& on_trial,
               const SisFallNote& note) {
  const std::optional<TrialName> name = parseTrialName(base);
  if (!name || !isSubject(folder)) {
    note(where + ": skipped, not a trial file");
    return;
  }
  SisFallTrial t;
  t.subject = folder;
  t.activity = name->activity;
  t.trial = name->trial;
  t.file = base;
  t.source = where;
  if (name->subject != folder)
    note(where + ": named for " + name->subject + ", taken as a trial of " + folder +
         " (its folder)");
  parseSisFallText(text, where, t, note);
  if (t.counts.size() < 2) {
    note(where + ": skipped, fewer than 2 samples");
    return;
  }
  on_trial(std::move(t));
}

void readArchive(const std::string& path, const std::function<void(SisFallTrial&&)>& on_trial,
                 const SisFallNote& note) {
  const std::string name = fs::path(path).filename().string();
  archive* a = archive_read_new();
  archive_read_support_filter_all(a);
  archive_read_support_format_all(a);
  std::map<std::string, std::string> files;  // member path → bytes, for name order
  if (archive_read_open_filename(a, path.c_str(), 1 << 16) != ARCHIVE_OK) {
    note(name + ": cannot open archive: " + archive_error_string(a));
    archive_read_free(a);
    return;
  }
  archive_entry* entry = nullptr;
  for (;;) {
    const int r = archive_read_next_header(a, &entry);
    if (r == ARCHIVE_EOF) break;
    if (r != ARCHIVE_OK && r != ARCHIVE_WARN) {
      note(name + ": corrupt archive, the rest of it is skipped: " + archive_error_string(a));
      break;
    }
    if (archive_entry_filetype(entry) != AE_IFREG) continue;
    std::string data;
    char buf[1 << 16];
    la_ssize_t n = 0;
    while ((n = archive_read_data(a, buf, sizeof buf)) > 0)
      data.append(buf, static_cast<std::size_t>(n));
    const std::string member = archive_entry_pathname(entry);
    if (n < 0) {
      std::string msg = name;
      msg.append(":").append(member).append(": corrupt archive member, skipped: ");
      note(msg.append(archive_error_string(a)));
      break;
    }
    files.emplace(member, std::move(data));
  }
  archive_read_free(a);
  for (const auto& [member, data] : files) {
    const fs::path p(member);
    std::string where = name;
    where.append(":").append(member);
    makeTrial(p.parent_path().filename().string(), p.filename().string(), where, data, on_trial,
              note);
  }
}

void readFolder(const std::string& path, const std::function<void(SisFallTrial&&)>& on_trial,
                const SisFallNote& note) {
  std::vector<fs::path> names;
  for (const auto& e : fs::directory_iterator(path))
    if (e.is_regular_file()) names.push_back(e.path());
  std::sort(names.begin(), names.end());
  const std::string folder = fs::path(path).filename().string();
  for (const auto& p : names) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    if (!in) {
      note(p.string() + ": cannot read, skipped");
      continue;
    }
    makeTrial(folder, p.filename().string(), p.string(), text.str(), on_trial, note);
  }
}

}  // namespace

msg::ImuSample SisFallTrial::sample(std::size_t i) const {
  msg::ImuSample s;
  s.t_ns = static_cast<std::int64_t>(i) * kSisFallSampleNs;
  const auto& c = counts[i];
  for (int k = 0; k < 3; ++k) {
    s.accel_mps2(k) = static_cast<double>(c[k]) * kAdxl345GPerCount * kGravity;
    s.gyro_rps(k) = static_cast<double>(c[3 + k]) * kItg3200DpsPerCount * kRadPerDeg;
  }
  return s;
}

std::size_t SisFallTrial::impactIndex() const {
  std::vector<std::int64_t> sq(counts.size());
  for (std::size_t i = 0; i < counts.size(); ++i) {
    const auto& c = counts[i];
    std::int64_t m = 0;
    for (int k = 0; k < 3; ++k)
      m += static_cast<std::int64_t>(c[k]) * c[k];
    sq[i] = m;
  }
  return static_cast<std::size_t>(std::max_element(sq.begin(), sq.end()) - sq.begin());
}

void parseSisFallText(std::string_view text, const std::string& where, SisFallTrial& trial,
                      const SisFallNote& note) {
  std::array<std::int32_t, 6> last{};
  std::array<std::int32_t, 9> row{};
  int lineno = 0;
  while (!text.empty()) {
    ++lineno;
    const auto nl = text.find('\n');
    const std::string_view raw = text.substr(0, nl);
    text = nl == std::string_view::npos ? std::string_view{} : text.substr(nl + 1);
    const std::string_view line = trim(raw);
    if (line.empty()) continue;
    if (parseLine(line, row)) {
      std::copy_n(row.begin(), 6, last.begin());
    } else {
      ++trial.malformed_lines;
      note(where + ":" + std::to_string(lineno) +
           ": malformed line (expected 9 integers ending in ';'), holding the previous sample");
    }
    trial.counts.push_back(last);
  }
}

std::vector<std::string> listSisFallSources(const std::string& dir,
                                            const std::vector<std::string>& subjects) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw std::runtime_error(dir + ": not a directory");
  auto wanted = [&](const std::string& s) {
    return subjects.empty() || std::find(subjects.begin(), subjects.end(), s) != subjects.end();
  };
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    const std::string ext = ".tar.xz";
    if (e.is_regular_file() && name.size() > ext.size() &&
        name.compare(name.size() - ext.size(), ext.size(), ext) == 0) {
      if (wanted(name.substr(0, name.size() - ext.size()))) out.push_back(e.path().string());
    } else if (e.is_directory() && isSubject(name) && wanted(name)) {
      out.push_back(e.path().string());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

void readSisFallSource(const std::string& path, const std::function<void(SisFallTrial&&)>& on_trial,
                       const SisFallNote& note) {
  if (fs::is_directory(path))
    readFolder(path, on_trial, note);
  else
    readArchive(path, on_trial, note);
}

std::string_view sisfallActivityName(std::string_view code) noexcept {
  static constexpr std::array<std::string_view, 19> kAdl = {
      "walking slowly",
      "walking quickly",
      "jogging slowly",
      "jogging quickly",
      "stairs up and down, slowly",
      "stairs up and down, quickly",
      "sit in a half-height chair slowly, get up",
      "sit in a half-height chair quickly, get up",
      "sit in a low chair slowly, get up",
      "sit in a low chair quickly, get up",
      "sitting, get up, collapse into the chair",
      "sitting, lie down slowly, sit again",
      "sitting, lie down quickly, sit again",
      "lying: back to side and back",
      "standing, bend at the knees, get up",
      "standing, bend without the knees, get up",
      "get into and out of a car",
      "stumble while walking (no fall)",
      "gentle jump, reaching high",
  };
  static constexpr std::array<std::string_view, 15> kFall = {
      "forward, walking, slip",
      "backward, walking, slip",
      "lateral, walking, slip",
      "forward, walking, trip",
      "forward, jogging, trip",
      "vertical, walking, fainting",
      "walking, fainting, hands on a table",
      "forward, trying to get up",
      "lateral, trying to get up",
      "forward, trying to sit down",
      "backward, trying to sit down",
      "lateral, trying to sit down",
      "forward, sitting, fainting or asleep",
      "backward, sitting, fainting or asleep",
      "lateral, sitting, fainting or asleep",
  };
  if (code.size() != 3 || (code[0] != 'D' && code[0] != 'F') || code[1] < '0' || code[1] > '9' ||
      code[2] < '0' || code[2] > '9')
    return {};
  const int n = (code[1] - '0') * 10 + (code[2] - '0');
  const auto& names = code[0] == 'D' ? std::span<const std::string_view>(kAdl)
                                     : std::span<const std::string_view>(kFall);
  return n >= 1 && static_cast<std::size_t>(n) <= names.size()
             ? names[static_cast<std::size_t>(n) - 1]
             : std::string_view{};
}

}  // namespace walker::app
