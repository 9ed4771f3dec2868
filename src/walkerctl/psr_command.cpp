// walkerctl psr: τ and k of a pair of series and the walk-forward prediction error of PSR
// against persistence, constant velocity and AR(2) (SPEC §5; docs/psr.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "walker/app/csv_columns.hpp"
#include "walker/app/walker_config.hpp"
#include "walker/predict/embedding.hpp"
#include "walker/predict/psr_evaluation.hpp"

namespace walker::ctl {

namespace {

struct Options {
  std::string csv;
  std::string x;
  std::string y;
  double rate_hz = 0.0;
  double horizon_s = 0.3;
  bool json = false;
  std::string config = "config/walkerd.toml";
  std::vector<std::string> overrides;
  std::vector<std::string> where;  // COL=VALUE, COL<VALUE, ...: all must hold
  std::string predictions;
  std::string mi;
};

/// The pair of series with non-finite rows dropped, and the optional score mask and time.
struct Series {
  std::vector<double> x, y, t;
  std::vector<std::uint8_t> mask;
  long dropped = 0;
};

/// One --where condition: COL OP VALUE with OP one of = < > <= >=.
struct Condition {
  std::string column;
  std::string op;
  double value = 0.0;
  bool holds(double v) const {
    if (op == "=") return v == value;
    if (op == "<") return v < value;
    if (op == ">") return v > value;
    if (op == "<=") return v <= value;
    return v >= value;
  }
};

Condition parseCondition(const std::string& text) {
  const std::size_t at = text.find_first_of("=<>");
  if (at == std::string::npos || at == 0)
    throw app::CsvError("--where \"" + text + "\": expected COL=VALUE, COL<VALUE or COL>VALUE");
  Condition c;
  c.column = text.substr(0, at);
  std::size_t value_at = at + 1;
  c.op = text.substr(at, 1);
  if (c.op != "=" && value_at < text.size() && text[value_at] == '=') c.op += text[value_at++];
  const std::string v = text.substr(value_at);
  char* end = nullptr;
  c.value = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0')
    throw app::CsvError("--where \"" + text + "\": \"" + v + "\" is not a number");
  return c;
}

Series readSeries(const Options& o) {
  std::vector<std::string> names{o.x, o.y};
  std::vector<Condition> where;
  for (const auto& w : o.where) {
    where.push_back(parseCondition(w));
    names.push_back(where.back().column);
  }
  const std::vector<std::string> header = app::readCsvHeader(o.csv);
  const bool has_time = std::find(header.begin(), header.end(), "t_s") != header.end();
  if (has_time) names.emplace_back("t_s");
  auto cols = app::readCsvColumns(o.csv, names);
  const std::vector<double>& cx = cols[o.x];
  const std::vector<double>& cy = cols[o.y];
  Series s;
  for (std::size_t i = 0; i < cy.size(); ++i) {
    if (!std::isfinite(cx[i]) || !std::isfinite(cy[i])) {
      ++s.dropped;
      continue;
    }
    s.x.push_back(cx[i]);
    s.y.push_back(cy[i]);
    s.t.push_back(has_time ? cols["t_s"][i] : static_cast<double>(i) / o.rate_hz);
    if (!where.empty()) {
      bool marked = true;
      for (const Condition& c : where)
        marked = marked && c.holds(cols[c.column][i]);
      s.mask.push_back(marked ? 1 : 0);
    }
  }
  return s;
}

void writeMi(const std::string& path, const predict::EmbeddingEstimate& e, double rate_hz) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot create");
  out << "tau_samples,tau_s,mi_bits\n";
  for (std::size_t i = 0; i < e.mutual_information.size(); ++i)
    out << i << ',' << static_cast<double>(i) / rate_hz << ','
        << nlohmann::json(e.mutual_information[i]).dump() << '\n';
  if (!out) throw std::runtime_error(path + ": write failed");
}

void writePredictions(const std::string& path, const Series& s, const predict::WalkForwardResult& r,
                      double rate_hz) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot create");
  out << "t_s,y";
  for (const int h : r.report_steps)
    out << ",psr_" << nlohmann::json(static_cast<double>(h) / rate_hz).dump();
  out << '\n';
  for (std::size_t i = 0; i < s.y.size(); ++i) {
    out << nlohmann::json(s.t[i]).dump() << ',' << nlohmann::json(s.y[i]).dump();
    for (const auto& p : r.predicted)
      out << ',' << (std::isfinite(p[i]) ? nlohmann::json(p[i]).dump() : std::string("nan"));
    out << '\n';
  }
  if (!out) throw std::runtime_error(path + ": write failed");
}

int runCommand(const Options& o) {
  app::WalkerConfig config = app::loadConfig(o.config, o.overrides);
  predict::WalkForwardOptions wf = app::walkForwardOptions(config.psr, o.rate_hz, o.horizon_s);
  wf.univariate = o.x == o.y;  // the auto mutual information case
  const Series s = readSeries(o);

  const predict::EmbeddingEstimate whole = predict::estimateEmbedding(
      wf.univariate ? std::span<const double>{} : std::span<const double>(s.x), s.y, wf.embedding);
  if (!o.mi.empty()) writeMi(o.mi, whole, o.rate_hz);
  if (!whole.ok()) {
    std::cerr << "walkerctl psr: " << o.csv << ": " << whole.reason << "\n";
    return kExitUsage;
  }
  const predict::WalkForwardResult r = predict::evaluateWalkForward(s.x, s.y, wf, s.mask);
  if (!o.predictions.empty()) writePredictions(o.predictions, s, r, o.rate_hz);

  using Json = nlohmann::ordered_json;  // the keys in the documented order
  auto num = [](double v) { return std::isfinite(v) ? Json(v) : Json(); };
  if (o.json) {
    Json j;
    j["tau_samples"] = whole.embedding.delay;
    j["tau_s"] = static_cast<double>(whole.embedding.delay) / o.rate_hz;
    j["k"] = whole.embedding.dimension;
    j["horizons"] = Json::array();
    for (std::size_t i = 0; i < r.report_steps.size(); ++i) {
      const predict::ForecastErrors& e = r.rmse[i];
      Json rmse;
      rmse["psr"] = num(e.psr);
      rmse["persistence"] = num(e.persistence);
      rmse["constant_velocity"] = num(e.constant_velocity);
      rmse["ar2"] = num(e.ar2);
      Json h;
      h["h_s"] = static_cast<double>(r.report_steps[i]) / o.rate_hz;
      h["rmse"] = rmse;
      j["horizons"].push_back(h);
    }
    std::cout << j.dump() << "\n";
    return kExitOk;
  }
  std::printf("psr: %s, x = %s, y = %s at %g Hz: %zu samples (%ld dropped as non-finite)\n",
              o.csv.c_str(), o.x.c_str(), o.y.c_str(), o.rate_hz, s.y.size(), s.dropped);
  std::printf("  whole file: tau = %d samples (%.3f s), k = %d (%s; %d MI bins)\n",
              whole.embedding.delay, whole.embedding.delay / o.rate_hz, whole.embedding.dimension,
              wf.univariate ? "auto mutual information" : "cross mutual information",
              whole.mi_bins);
  std::string where_text;
  for (const auto& w : o.where)
    where_text += (where_text.empty() ? " where " : " and ") + w;
  std::printf(
      "  walk-forward: %ld forecasts, %ld scored%s; %d re-estimations (%d not enough "
      "information); persistence fallbacks %.1f %%, mean persistence weight %.2f; %s\n",
      r.predictions, r.scored, where_text.c_str(), r.reestimations, r.failed_reestimations,
      r.predictions > 0
          ? 100.0 * static_cast<double>(r.fallbacks) / static_cast<double>(r.predictions)
          : 0.0,
      r.mean_persistence_weight, predict::toString(wf.psr.fit.method));
  std::map<std::pair<int, int>, int> used;
  for (const auto& e : r.embeddings)
    ++used[{e.delay, e.dimension}];
  std::string used_text;
  for (const auto& [e, count] : used)
    used_text += " " + std::to_string(e.first) + "/" + std::to_string(e.second) + " (" +
                 std::to_string(count) + "x)";
  std::printf("  tau/k taken by the re-estimations:%s\n",
              used_text.empty() ? " none (the initial values throughout)" : used_text.c_str());
  std::printf("  %-8s %-10s %-12s %-10s %-10s %s\n", "horizon", "PSR", "persistence", "const-vel",
              "AR(2)", "PSR/persistence");
  for (std::size_t i = 0; i < r.report_steps.size(); ++i) {
    const predict::ForecastErrors& e = r.rmse[i];
    std::printf("  %-8.3g %-10.5f %-12.5f %-10.5f %-10.5f %.3f\n", r.report_steps[i] / o.rate_hz,
                e.psr, e.persistence, e.constant_velocity, e.ar2, e.psr / e.persistence);
  }
  return kExitOk;
}

}  // namespace

void addPsrCommand(CLI::App& app, Action& run) {
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "psr", "Delay, embedding dimension and walk-forward PSR prediction error of a CSV series");
  cmd->add_option("--csv", o->csv, "CSV file with a header line (e.g. scenario telemetry)")
      ->required();
  cmd->add_option("--x", o->x, "Companion column (IMU angular rate); = --y: univariate")
      ->required();
  cmd->add_option("--y", o->y, "Column to predict (patient velocity)")->required();
  cmd->add_option("--rate", o->rate_hz, "Sample rate of the rows (Hz)")
      ->required()
      ->check(CLI::Range(0.001, 1e6));
  cmd->add_option("--horizon", o->horizon_s, "Longest forecast (s); scored every 0.1 s")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 1e3));
  cmd->add_flag("--json", o->json, "Print one JSON object");
  cmd->add_option("--config", o->config, "Configuration file ([psr] section)")
      ->capture_default_str();
  cmd->add_option("--set", o->overrides, "Override a configuration key: key=value (TOML value)");
  cmd->add_option("--where", o->where,
                  "Score only forecasts whose whole span meets COL=V, COL<V, COL>V, COL<=V or "
                  "COL>=V (repeatable: all must hold; the predictor still sees every row)");
  cmd->add_option("--predictions", o->predictions, "Write the walk-forward forecasts (CSV)");
  cmd->add_option("--mi", o->mi, "Write the whole file's delayed mutual information (CSV)");
  cmd->callback([o, &run] {
    run = [o] {
      try {
        return runCommand(*o);
      } catch (const app::ConfigError& e) {
        std::cerr << "walkerctl psr: " << e.what() << "\n";
        return kExitUsage;
      } catch (const app::CsvError& e) {
        std::cerr << "walkerctl psr: " << e.what() << "\n";
        return kExitUsage;
      }
    };
  });
}

}  // namespace walker::ctl
