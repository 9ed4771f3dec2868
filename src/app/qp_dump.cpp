#include "walker/app/qp_dump.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "walker/app/qp_json.hpp"

namespace walker::app {

QpDumpWriter::QpDumpWriter(std::string dir) : dir_(std::move(dir)) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec || !std::filesystem::is_directory(dir_))
    throw QpJsonError(dir_ + ": cannot create the dump directory");
}

void QpDumpWriter::onQp(const qp::QpView& problem, std::span<const qp::ActiveConstraint> warm_start,
                        const qp::QpResult& result, const qp::ConstVectorMap& solution) {
  nlohmann::json j = qpToJson(problem, warm_start);
  j["result"] = resultToJson(result, solution);
  char name[32];
  std::snprintf(name, sizeof name, "/qp_%06ld.json", count_);
  std::ofstream out(dir_ + name);
  out << j.dump() << "\n";
  if (!out) throw QpJsonError(dir_ + name + ": write failed");
  ++count_;
}

}  // namespace walker::app
