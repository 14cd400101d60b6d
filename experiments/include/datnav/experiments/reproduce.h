// reproduce: one of the paper's tables end to end, as a plan of datnav
// commands run one after another (scenes, episodes, the state cache with
// features, training of every row and seed, evaluation on test, the tables),
// each skipped when it has finished before. The manifest lists every command
// with its wall time.
//
// For a cluster (`datnav submit reproduce`): --prepare-only runs the shared
// stages (scenes, episodes, cache) and stops; --shard i/N then trains and
// tests only the rows x seeds whose index % N == i, each shard recording its
// stages in manifest.shard-I-of-N.json; the same command without either runs
// what is left (the tables) and merges the shards' records into manifest.json.
//
// The commands run as children of this executable (/proc/self/exe with the
// same CLI), so the program that calls run_reproduction() must be datnav.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace datnav {

// What `datnav reproduce` was asked (its flags; defaults as the CLI's).
struct ReproduceConfig {
  // Every stage's --detector: the shipped learned detector of the table's
  // target set (learned, or models/detector-robothor-cpu.pt for robothor).
  std::string detector = "learned";
  bool sample = false;  // test with --sample
  std::string table = "sota";
  int seeds = 3;
  std::string budget = "quick";
  std::string protocol = "paper";
  std::string out;
  std::string scenes;  // an existing library instead of generating one
  std::string types = "kitchen,living_room,bedroom,bathroom";
  std::string floorplans = "1-30";
  std::string pack = "auto";
  int per_type = 250;
  int jobs = 2;
  int size = 300;        // render side of the cache, training and evaluation
  int parallel = 2;      // chains (train + test of one row and seed) run at once
  std::string rows;      // only these rows (names or variants), comma separated
  std::string add_rows;  // DAT variants trained and tested beside the table's rows
  // Budget overrides (-1: the budget's).
  std::int64_t imitation_updates = -1, updates = -1;
  int envs = -1, rollout = -1, val_every = -1;
  bool dry_run = false;
  bool prepare_only = false;
  std::string shard;  // "i/N", or "" for every row and seed
  // Folders of committed records (experiments/records.h): runs found there
  // with this configuration are taken instead of trained; runs that finish
  // here are written into the first.
  std::vector<std::string> results;
};

// Runs the reproduction: progress on stderr, the table on stdout. Returns the
// exit code: 0, 1 after an error (printed as "datnav: ..."), 130 when
// interrupted (SIGINT / SIGTERM are forwarded to the running commands, which
// stop cleanly; rerunning continues).
int run_reproduction(const ReproduceConfig& config);

}  // namespace datnav
