#pragma once
// Named numeric columns of a CSV file with a header line (a telemetry file, a recording):
// what `walkerctl psr` reads. Cells parse as doubles ("nan" and empty cells become NaN, for
// the caller to drop and count); anything else is an error naming the line and the column.
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace walker::app {

/// Bad input file: missing file or column, unparsable cell. The message names what is wrong.
class CsvError : public std::runtime_error {
 public:
  explicit CsvError(const std::string& what) : std::runtime_error(what) {}
};

/// The column names of the header line. Throws CsvError for a missing or empty file.
std::vector<std::string> readCsvHeader(const std::string& path);

/// Reads the columns `names` (duplicates allowed) of `path`. Throws CsvError naming a missing
/// column ("FILE: no column \"imu_gq\" (columns: t_s, ...)"), the file, or the bad cell.
std::map<std::string, std::vector<double>> readCsvColumns(const std::string& path,
                                                          const std::vector<std::string>& names);

}  // namespace walker::app
