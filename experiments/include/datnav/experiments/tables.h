// The paper's tables as experiments: which rows (DAT variants) each table
// trains and the training budgets `datnav reproduce` runs them under.
// Plain data, no LibTorch.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "datnav/base/expected.h"

namespace datnav {

// A row of a paper table: its name in the table and the DAT variant it
// trains (datnav/dat/config.h), "" for the random agent.
struct TableRow {
  std::string name;
  std::string variant;
};

// The memory figure's stored-node counts L (the paper's range; 27 is DAT's).
std::vector<int> memory_lengths();

// The rows of `table` (sota, phase, robothor, ablation, tamsa, structures,
// memory: TOMG, object and image features x memory_lengths(), as variants
// memory-FEATURE-L with TOMG L = 27 being "dat"), in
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

// What the memory table reads beside a row's records file: the training run's
// own record, runs/RUN/config.txt and log.csv, next to the file (a committed
// folder: FOLDER/RUN.jsonl.gz, FOLDER/runs/RUN/) or one folder up (reproduce's
// OUT/results/RUN.jsonl, OUT/runs/RUN/).
struct RunFacts {
  std::int64_t memory_bytes = -1;  // DatConfig::memory_bytes_per_agent()
  double steps_per_second = -1;    // env steps per second over the RL phase's log rows
};
// An error names the file that is missing or malformed.
Expected<RunFacts> run_facts(const std::string& records_file);

// "quick" (the cpu preset, sized for a 2-core machine) or "paper" (the paper
// preset and a long run); any other name gives the quick budget.
TrainingBudget training_budget(const std::string& name);

}  // namespace datnav
