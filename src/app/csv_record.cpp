#include "walker/app/csv_record.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace walker::app {

CsvFile::CsvFile(const std::string& path, const std::string& header) : path_(path) {
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr)
    throw std::runtime_error(path + ": cannot create file: " + std::strerror(errno));
  writeLine(header);
}

CsvFile::~CsvFile() {
  if (file_ != nullptr) std::fclose(file_);
}

void CsvFile::writeLine(const std::string& line) {
  if (file_ == nullptr) return;
  failed_ = failed_ || std::fputs(line.c_str(), file_) < 0 || std::fputc('\n', file_) == EOF;
}

void CsvFile::close() {
  if (file_ == nullptr) return;
  const bool flush_failed = std::fflush(file_) != 0;
  const bool close_failed = std::fclose(file_) != 0;
  file_ = nullptr;
  if (failed_ || flush_failed || close_failed)
    throw std::runtime_error(path_ + ": error writing file");
}

}  // namespace walker::app
