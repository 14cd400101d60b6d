#include "datnav/experiments/tables.h"

namespace datnav {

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

}  // namespace datnav
