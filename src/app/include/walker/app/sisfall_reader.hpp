#pragma once
// Reads SisFall trials (Sucerquia et al., Sensors 17(1):198, 2017) as distributed: plain
// `SUBJECT/<ACT>_<SUBJ>_Rnn.txt` files in subject folders, and `SUBJECT.tar.xz` archives read
// directly with libarchive (one sequential pass, nothing unpacked to disk). The same rules as
// tools/fall/sisfall.py, which the model was trained with:
//
// * a trial's subject is its folder, not its name (SA15/ holds D17_SE15_R0x.txt: SA15's D17);
// * anything that is not a trial file (desktop.ini, images.rar) is skipped with a note;
// * a line that is not 9 comma-separated integers ending in ';' is reported with file and line,
//   and holds the previous good row (so later samples keep their time); the rest continues;
// * an unreadable or corrupt archive is a note too: the other subjects are still evaluated.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "walker/msg/messages.hpp"

namespace walker::app {

inline constexpr int kSisFallRateHz = 200;
inline constexpr std::int64_t kSisFallSampleNs = 5'000'000;

struct SisFallTrial {
  std::string subject;   // the folder
  std::string activity;  // "F01" … "F15", "D01" … "D19"
  int trial = 0;
  std::string file;    // the file's own name
  std::string source;  // where it was read: "SA01.tar.xz:SA01/F01_SA01_R01.txt" or a path
  // ADXL345 x, y, z and ITG3200 x, y, z counts per sample (the MMA8451Q, ±8 g, saturates in
  // falls and is not used), sensor axes.
  std::vector<std::array<std::int32_t, 6>> counts;
  int malformed_lines = 0;

  bool isFall() const { return !activity.empty() && activity[0] == 'F'; }
  /// Sample i in physical units, sensor axes: ADXL345 ±16 g / 13 bit → m/s², ITG3200
  /// ±2000 °/s / 16 bit → rad/s; t = i · 5 ms from the start of the file.
  msg::ImuSample sample(std::size_t i) const;
  /// Index of the |acc| peak (integer counts, first of equal maxima).
  std::size_t impactIndex() const;
};

/// Notes are problems that did not stop the reading: "SA04/images.rar: skipped, not a trial
/// file", "SA01.tar.xz:SA01/F01_SA01_R01.txt:17: malformed line …".
using SisFallNote = std::function<void(const std::string&)>;

/// The archives and subject folders directly under `dir` that pass `subjects` (empty: all), in
/// name order. Throws std::runtime_error when `dir` cannot be listed.
std::vector<std::string> listSisFallSources(const std::string& dir,
                                            const std::vector<std::string>& subjects = {});

/// Calls `on_trial` for every trial of one source (an archive or a subject folder, as listed),
/// in name order.
void readSisFallSource(const std::string& path, const std::function<void(SisFallTrial&&)>& on_trial,
                       const SisFallNote& note);

/// What a SisFall activity code stands for (Sucerquia et al. 2017, Tables 1 and 2): "D17" →
/// "get into and out of a car"; an unknown code gives "".
std::string_view sisfallActivityName(std::string_view code) noexcept;

/// Parses one trial file's text (exposed for tests). `where` names it in notes.
void parseSisFallText(std::string_view text, const std::string& where, SisFallTrial& trial,
                      const SisFallNote& note);

}  // namespace walker::app
