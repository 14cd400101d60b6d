#include "datnav/experiments/tables.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "datnav/dat/config.h"

namespace datnav {

std::vector<int> memory_lengths() { return {10, 20, 27, 40}; }

std::vector<TableRow> table_rows(const std::string& table) {
  // Rows that are the same model in several tables train the same variant,
  // so that one run's committed records serve every table (records.h): the
  // baseline is ablation row 1, DOA (the paper's SOTA row and single thinking
  // in its phase table) ablation row 3 (Associate + Pretrain, the DOA-style
  // search thinking), and DAT ablation row 9, TAMSA A5 and the dual structure.
  if (table == "sota") {
    return {{"Random", ""}, {"Baseline", "ablation-1"}, {"DOA", "ablation-3"}, {"DAT", "dat"}};
  }
  if (table == "robothor") return {{"Random", ""}, {"Baseline", "ablation-1"}, {"DAT", "dat"}};
  if (table == "phase") {
    return {{"Baseline", "ablation-1"},
            {"Single thinking (DOA)", "ablation-3"},
            {"Dual thinking (DAT)", "dat"}};
  }
  if (table == "ablation") {
    std::vector<TableRow> rows;
    for (int r = 1; r <= 9; ++r) {
      rows.push_back(
          {"Row " + std::to_string(r), r == 9 ? "dat" : "ablation-" + std::to_string(r)});
    }
    return rows;
  }
  if (table == "tamsa") {
    return {{"AvgPool", "tamsa-avgpool"}, {"Transformer", "tamsa-transformer"},
            {"TCN", "tamsa-tcn"},         {"A1", "tamsa-a1"},
            {"A2 (TA)", "tamsa-a2"},      {"A3 (MS)", "tamsa-a3"},
            {"A4 (TA+MS)", "tamsa-a4"},   {"A5 (TAMSA)", "dat"}};
  }
  if (table == "memory") {
    std::vector<TableRow> rows;
    for (const auto& [label, feature] : std::vector<std::pair<std::string, std::string>>{
             {"TOMG", "tomg"}, {"Object", "object"}, {"Image", "image"}}) {
      for (const int l : memory_lengths()) {
        const std::string variant = "memory-" + feature + "-" + std::to_string(l);
        rows.push_back({label + " " + std::to_string(l) + " nodes",
                        feature == "tomg" && l == 27 ? "dat" : variant});
      }
    }
    return rows;
  }
  return {{"Completely separated", "completely-separated"},
          {"Partially separated", "partially-separated"},
          {"Dual (DAT)", "dat"}};
}

TrainingBudget training_budget(const std::string& name) {
  TrainingBudget b;
  if (name == "paper") {
    b.preset = "paper";
    b.imitation_updates = 5000;
    b.updates = 40000;
    b.val_every = 2000;
  }
  return b;
}

namespace {

Expected<std::string> read_all(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    return make_error(path.string(), "cannot read (the memory table needs the run's record)");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Env steps per second between the first and the last RL row of a training log.
Expected<double> rl_steps_per_second(const std::filesystem::path& log) {
  auto text = read_all(log);
  if (!text) return text.error();
  std::istringstream in(*text);
  std::string line;
  std::getline(in, line);  // header
  const std::string expected = "update,phase,";
  if (line.rfind(expected, 0) != 0) return make_error(log.string(), "not a datnav training log");
  bool first = true;
  double steps0 = 0, time0 = 0, steps1 = 0, time1 = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::istringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    if (cells.size() < 14) return make_error(log.string(), "short row: " + line);
    if (cells[1] == "imitation") continue;
    try {
      const double steps = std::stod(cells[11]), elapsed = std::stod(cells[13]);
      if (first) {
        steps0 = steps;
        time0 = elapsed;
        first = false;
      }
      steps1 = steps;
      time1 = elapsed;
    } catch (const std::exception&) {
      return make_error(log.string(), "bad number in row: " + line);
    }
  }
  if (first || !(time1 > time0)) return -1.0;  // fewer than two RL rows: unknown
  return (steps1 - steps0) / (time1 - time0);
}

}  // namespace

Expected<RunFacts> run_facts(const std::string& records_file) {
  namespace fs = std::filesystem;
  const fs::path file(records_file);
  std::string run = file.filename().string();
  for (const std::string ext : {".gz", ".jsonl"})
    if (run.size() > ext.size() && run.compare(run.size() - ext.size(), ext.size(), ext) == 0)
      run.resize(run.size() - ext.size());
  fs::path dir = file.parent_path() / "runs" / run;
  if (!fs::is_directory(dir)) dir = file.parent_path().parent_path() / "runs" / run;
  if (!fs::is_directory(dir))
    return make_error(records_file, "no training record runs/" + run + " beside it or above it");
  RunFacts facts;
  auto config_text = read_all(dir / "config.txt");
  if (!config_text) return config_text.error();
  auto config = dat::run_config_from_text(*config_text);
  if (!config) return make_error((dir / "config.txt").string(), config.error().message);
  facts.memory_bytes = config->memory_bytes_per_agent();
  auto rate = rl_steps_per_second(dir / "log.csv");
  if (!rate) return rate.error();
  facts.steps_per_second = *rate;
  return facts;
}

}  // namespace datnav
