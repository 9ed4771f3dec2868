#include "walker/app/csv_columns.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <string_view>

namespace walker::app {

namespace {

std::vector<std::string_view> splitLine(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(line.substr(start, comma == std::string_view::npos ? comma : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

bool parseCell(std::string_view cell, double& out) {
  cell = trim(cell);
  if (cell.empty()) {
    out = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  if (cell.front() == '+') cell.remove_prefix(1);
  const auto res = std::from_chars(cell.data(), cell.data() + cell.size(), out);
  return res.ec == std::errc() && res.ptr == cell.data() + cell.size();
}

}  // namespace

std::vector<std::string> readCsvHeader(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CsvError(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) throw CsvError(path + ": empty file (no header line)");
  std::vector<std::string> columns;
  for (const auto h : splitLine(line))
    columns.emplace_back(trim(h));
  return columns;
}

namespace {

/// FILE.csv → FILE.truth.csv (the simulator's truth beside a run's telemetry).
std::string truthBeside(const std::string& path) {
  const auto dot = path.find_last_of('.');
  const auto slash = path.find_last_of('/');
  const bool has_ext = dot != std::string::npos && (slash == std::string::npos || dot > slash);
  return (has_ext ? path.substr(0, dot) : path) + ".truth.csv";
}

std::map<std::string, std::vector<double>> readColumnsOf(const std::string& path,
                                                         const std::vector<std::string>& names);

}  // namespace

std::map<std::string, std::vector<double>> readCsvColumns(const std::string& path,
                                                          const std::vector<std::string>& names) {
  // Columns the file lacks are taken from its truth file when there is one (a simulated run's
  // telemetry holds what the daemon measured; FILE.truth.csv what the simulator knows).
  const std::string truth = truthBeside(path);
  std::ifstream probe(truth);
  if (!probe || truth == path) return readColumnsOf(path, names);
  const std::vector<std::string> own = readCsvHeader(path);
  std::vector<std::string> here, there;
  for (const auto& n : names)
    (std::find(own.begin(), own.end(), n) != own.end() ? here : there).push_back(n);
  if (there.empty()) return readColumnsOf(path, names);
  auto out = readColumnsOf(path, here);
  const auto more = readColumnsOf(truth, there);
  const std::size_t rows = here.empty() ? more.begin()->second.size() : out.begin()->second.size();
  for (const auto& [name, column] : more) {
    if (column.size() != rows) {
      std::string message = truth;
      message += ": " + std::to_string(column.size()) + " rows, ";
      message += path;
      message += " has " + std::to_string(rows);
      throw CsvError(message);
    }
    out[name] = column;
  }
  return out;
}

namespace {

std::map<std::string, std::vector<double>> readColumnsOf(const std::string& path,
                                                         const std::vector<std::string>& names) {
  const std::vector<std::string> columns = readCsvHeader(path);
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // the header, read above

  std::map<std::string, std::vector<double>> out;
  std::vector<std::pair<std::size_t, std::vector<double>*>> wanted;
  for (const auto& name : names) {
    if (out.count(name) != 0) continue;  // asked twice (x and y the same column): read once
    std::size_t index = columns.size();
    for (std::size_t i = 0; i < columns.size() && index == columns.size(); ++i)
      if (columns[i] == name) index = i;
    if (index == columns.size()) {
      std::string message = path;
      message += ": no column \"";
      message += name;
      message += "\" (columns: ";
      for (std::size_t i = 0; i < columns.size(); ++i) {
        if (i > 0) message += ", ";
        message += columns[i];
      }
      message += ")";
      throw CsvError(message);
    }
    wanted.emplace_back(index, &out[name]);
  }

  long lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (trim(line).empty()) continue;
    const std::vector<std::string_view> cells = splitLine(line);
    for (const auto& [index, column] : wanted) {
      if (index >= cells.size())
        throw CsvError(path + ":" + std::to_string(lineno) + ": " + std::to_string(cells.size()) +
                       " cells, column \"" + columns[index] + "\" missing");
      double v = 0.0;
      if (!parseCell(cells[index], v))
        throw CsvError(path + ":" + std::to_string(lineno) + ": column \"" + columns[index] +
                       "\": not a number: \"" + std::string(trim(cells[index])) + "\"");
      column->push_back(v);
    }
  }
  return out;
}

}  // namespace

}  // namespace walker::app
