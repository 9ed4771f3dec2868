// The SisFall reader: units, axes, malformed lines, stray and misnamed files, archives.
#include "walker/app/sisfall_reader.hpp"

#include <archive.h>
#include <archive_entry.h>
#include <gtest/gtest.h>

#include "temp_folder.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

namespace walker::app {
namespace {

namespace fs = std::filesystem;

const std::string kTwoRows =
    "  -9,-257, -25,  84, 247,  27,-120,-987,  63;\r\n"
    "   1,-277, -24, 127, 286,  57, -81,-1062,  69;\r\n";

struct TempDir : test::TempFolder {
  TempDir() : TempFolder("walker-sisfall") {}
};

struct ReadResult {
  std::vector<SisFallTrial> trials;
  std::vector<std::string> notes;
};

ReadResult readAll(const std::string& source) {
  ReadResult r;
  readSisFallSource(
      source, [&](SisFallTrial&& t) { r.trials.push_back(std::move(t)); },
      [&](const std::string& n) { r.notes.push_back(n); });
  return r;
}

TEST(SisFallReader, ConvertsCountsWithTheDatasetsFormulas) {
  SisFallTrial t;
  std::vector<std::string> notes;
  parseSisFallText(kTwoRows, "x.txt", t, [&](const std::string& n) { notes.push_back(n); });
  ASSERT_EQ(t.counts.size(), 2u);
  EXPECT_TRUE(notes.empty());
  const msg::ImuSample s = t.sample(1);
  EXPECT_EQ(s.t_ns, 5'000'000);
  EXPECT_DOUBLE_EQ(s.accel_mps2.y(), -277 * 32.0 / 8192.0 * 9.80665);  // ADXL345, ±16 g
  EXPECT_DOUBLE_EQ(s.gyro_rps.x(), 127 * 4000.0 / 65536.0 * std::numbers::pi / 180.0);
}

TEST(SisFallReader, AMalformedLineIsReportedWithFileAndLineAndHoldsThePreviousSample) {
  SisFallTrial t;
  std::vector<std::string> notes;
  const std::string text = kTwoRows + "1,2,3;\r\n" + "\r\n" + "4,5,6,7,8,9,1,2,x;\n" + kTwoRows;
  parseSisFallText(text, "SA01/F01_SA01_R01.txt", t,
                   [&](const std::string& n) { notes.push_back(n); });
  ASSERT_EQ(notes.size(), 2u);
  EXPECT_NE(notes[0].find("SA01/F01_SA01_R01.txt:3: malformed line"), std::string::npos)
      << notes[0];
  EXPECT_NE(notes[1].find("SA01/F01_SA01_R01.txt:5: malformed line"), std::string::npos)
      << notes[1];
  ASSERT_EQ(t.counts.size(), 6u);  // the blank line is no sample; the bad ones keep their slot
  EXPECT_EQ(t.counts[2], t.counts[1]);
  EXPECT_EQ(t.counts[3], t.counts[1]);
  EXPECT_EQ(t.malformed_lines, 2);
}

TEST(SisFallReader, FoldersSkipStrayFilesAndTakeTheSubjectFromTheFolder) {
  TempDir d;
  d.write("SA15/D17_SE15_R01.txt", kTwoRows);
  d.write("SA15/F01_SA15_R02.txt", kTwoRows + kTwoRows);
  d.write("SA15/desktop.ini", "[.ShellClassInfo]\n");
  d.write("README.txt", "not a subject");
  const auto sources = listSisFallSources(d.path().string());
  ASSERT_EQ(sources.size(), 1u);
  const auto [trials, notes] = readAll(sources[0]);
  ASSERT_EQ(trials.size(), 2u);
  EXPECT_EQ(trials[0].file, "D17_SE15_R01.txt");
  EXPECT_EQ(trials[0].subject, "SA15");
  EXPECT_EQ(trials[1].activity, "F01");
  EXPECT_TRUE(trials[1].isFall());
  ASSERT_EQ(notes.size(), 2u);
  EXPECT_NE(notes[0].find("named for SE15, taken as a trial of SA15"), std::string::npos);
  EXPECT_NE(notes[1].find("desktop.ini: skipped, not a trial file"), std::string::npos);
}

void writeTarXz(const fs::path& path,
                const std::vector<std::pair<std::string, std::string>>& files) {
  archive* a = archive_write_new();
  archive_write_add_filter_xz(a);
  archive_write_set_format_pax_restricted(a);
  ASSERT_EQ(archive_write_open_filename(a, path.c_str()), ARCHIVE_OK);
  for (const auto& [name, data] : files) {
    archive_entry* e = archive_entry_new();
    archive_entry_set_pathname(e, name.c_str());
    archive_entry_set_size(e, static_cast<la_int64_t>(data.size()));
    archive_entry_set_filetype(e, AE_IFREG);
    archive_entry_set_perm(e, 0644);
    archive_write_header(a, e);
    archive_write_data(a, data.data(), data.size());
    archive_entry_free(e);
  }
  archive_write_close(a);
  archive_write_free(a);
}

TEST(SisFallReader, ReadsTarXzArchivesDirectlyInNameOrder) {
  TempDir d;
  writeTarXz(d.path() / "SE02.tar.xz", {{"SE02/D05_SE02_R02.txt", kTwoRows + kTwoRows},
                                        {"SE02/D01_SE02_R01.txt", kTwoRows},
                                        {"SE02/desktop.ini", "x"}});
  const auto sources = listSisFallSources(d.path().string(), {"SE02"});
  ASSERT_EQ(sources.size(), 1u);
  const auto [trials, notes] = readAll(sources[0]);
  ASSERT_EQ(trials.size(), 2u);
  EXPECT_EQ(trials[0].file, "D01_SE02_R01.txt");
  EXPECT_EQ(trials[1].counts.size(), 4u);
  EXPECT_EQ(trials[0].source, "SE02.tar.xz:SE02/D01_SE02_R01.txt");
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_TRUE(listSisFallSources(d.path().string(), {"SA01"}).empty());
}

TEST(SisFallReader, ACorruptArchiveIsANoteNotAFailure) {
  TempDir d;
  d.write("SA01.tar.xz", "this is not xz data");
  std::vector<std::string> notes;
  readSisFallSource((d.path() / "SA01.tar.xz").string(), [](SisFallTrial&&) { FAIL(); },
                    [&](const std::string& n) { notes.push_back(n); });
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("SA01.tar.xz"), std::string::npos) << notes[0];
}

TEST(SisFallReader, TheImpactIsTheFirstPeakOfTheCountMagnitude) {
  SisFallTrial t;
  t.counts = {{0, 256, 0, 0, 0, 0}, {0, 0, 900, 0, 0, 0}, {900, 0, 0, 0, 0, 0}, {1, 1, 1, 0, 0, 0}};
  EXPECT_EQ(t.impactIndex(), 1u);  // equal peaks on two axes: the first
}

TEST(SisFallReader, ListingAMissingDirectoryThrowsNamingIt) {
  EXPECT_THROW(listSisFallSources("/nonexistent/sisfall"), std::runtime_error);
}

TEST(SisFallReader, ActivityCodesHaveTheDatasetsNamesAndUnknownOnesNone) {
  EXPECT_EQ(sisfallActivityName("D01"), "walking slowly");
  EXPECT_EQ(sisfallActivityName("D19"), "gentle jump, reaching high");
  EXPECT_EQ(sisfallActivityName("F01"), "forward, walking, slip");
  EXPECT_EQ(sisfallActivityName("F15"), "lateral, sitting, fainting or asleep");
  for (const char* bad : {"D00", "D20", "F16", "X01", "F1", "F011", "", "D0a"})
    EXPECT_EQ(sisfallActivityName(bad), "") << bad;
}

}  // namespace
}  // namespace walker::app
