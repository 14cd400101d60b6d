#include "datnav/experiments/tables.h"

namespace datnav {

std::vector<TableRow> table_rows(const std::string& table) {
  if (table == "sota" || table == "phase" || table == "robothor") {
    return {{"Random", ""}, {"Baseline", "ablation-1"}, {"DAT", "dat"}};
  }
  if (table == "ablation") {
    std::vector<TableRow> rows;
    for (int r = 1; r <= 9; ++r) {
      rows.push_back({"Row " + std::to_string(r), "ablation-" + std::to_string(r)});
    }
    return rows;
  }
  if (table == "tamsa") {
    return {{"AvgPool", "tamsa-avgpool"}, {"Transformer", "tamsa-transformer"},
            {"TCN", "tamsa-tcn"},         {"A1", "tamsa-a1"},
            {"A2 (TA)", "tamsa-a2"},      {"A3 (MS)", "tamsa-a3"},
            {"A4 (TA+MS)", "tamsa-a4"},   {"A5 (TAMSA)", "tamsa-a5"}};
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
