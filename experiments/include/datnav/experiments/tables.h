// The paper's tables as experiments: which rows (DAT variants) each table
// trains and the training budgets `datnav reproduce` runs them under.
// Plain data, no LibTorch.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace datnav {

// A row of a paper table: its name in the table and the DAT variant it
// trains (datnav/dat/config.h), "" for the random agent.
struct TableRow {
  std::string name;
  std::string variant;
};

// The rows of `table` (sota, phase, robothor, ablation, tamsa, structures), in
// the paper's order: sota Random, Baseline, DOA, DAT; robothor Random,
// Baseline, DAT; phase Baseline, single thinking (DOA), dual thinking (DAT);
// ablation rows 1-9; tamsa 8 rows; structures 3. A model that stands in
// several tables is one variant in all of them (DAT is "dat", not
// "ablation-9" or "tamsa-a5"), so that its records serve each. An unknown
// name gives the structures rows.
std::vector<TableRow> table_rows(const std::string& table);

// Training sizes of a budget, per row and seed.
struct TrainingBudget {
  std::string preset = "cpu";
  std::int64_t imitation_updates = 600;
  std::int64_t updates = 800;
  int envs = 64;
  int rollout = 32;
  int val_every = 100;
};

// "quick" (the cpu preset, sized for a 2-core machine) or "paper" (the paper
// preset and a long run); any other name gives the quick budget.
TrainingBudget training_budget(const std::string& name);

}  // namespace datnav
