// Internal to datnav_experiments: one invocation of datnav reproduce (the
// Reproduction class; its plan in reproduce_plan.cpp, its stages, manifest and
// committed records in reproduce.cpp) and the helpers both files use.
#pragma once

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "datnav/base/file_io.h"
#include "datnav/dat/config.h"
#include "datnav/eval/runner.h"
#include "datnav/experiments/records.h"
#include "datnav/experiments/tables.h"

#include "datnav/experiments/reproduce.h"

namespace datnav::reproduction {

namespace fs = std::filesystem;

// Set by SIGINT and SIGTERM while a reproduction runs (reproduce.cpp).
extern std::atomic<bool> g_reproduce_stop;

struct Stage {
  std::string name;
  std::vector<std::string> argv;  // datnav arguments (without the program)
  fs::path done;                  // marker written when the stage succeeded
  fs::path stdout_file;           // the command's output, when it is a product
  int chain = -1;  // stages of one chain run in order, chains side by side; -1: alone
};

std::string quoted(const std::vector<std::string>& argv);

// Starts this executable with `argv` (stdout to `stdout_file`.tmp when given);
// returns the child's pid, or -1.
pid_t spawn_child(const std::vector<std::string>& argv, const fs::path& stdout_file);

// The exit code of a finished child (128 + signal when killed); its stdout
// file is renamed into place on success and removed otherwise.
int finish_child(int status, const fs::path& stdout_file);

// Writes `text` to `file` atomically and checked (sim/file_io.h).
bool write_atomic(const fs::path& file, const std::string& text);

std::string read_first_line(const fs::path& file);

int fail(const std::string& message);

// A row x seed of the plan: its folders and the commands of its stages.
struct RunFiles {
  std::string row, variant;
  int seed;
  fs::path dir, results;
  std::uint64_t eval_seed;
  std::vector<std::string> train, test;  // the stages' commands (train empty: random)
};

using Clock = std::chrono::steady_clock;

// A stage's command while it runs.
struct Running {
  std::size_t stage;
  std::vector<std::string> argv;
  Clock::time_point t0;
};

// One invocation of datnav reproduce: the plan (scenes, episodes, cache, every
// row x seed's training and test, the tables), then its stages run in order,
// chains side by side (--parallel), the manifest and the committed records
// (--results) kept up to date as each stage ends.
class Reproduction {
 public:
  explicit Reproduction(const ReproduceConfig& config) : args(&config) {}
  int run();

 private:
  // The plan (a nullopt: go on; a value: the exit code).
  std::optional<int> choose_rows();
  std::optional<int> plan_stages();
  std::optional<int> plan_run(const TableRow& row, int s);
  std::optional<int> select_stages();  // --prepare-only, --shard
  // The manifest: this folder's, its shards', the settings of this invocation.
  std::optional<int> open_manifest();
  std::optional<int> load_manifest(const fs::path& file, nlohmann::json& into);
  bool save_manifest();
  // Committed records (--results).
  std::vector<std::pair<std::string, std::string>> roles_of(const RunFiles* rf) const;
  std::string name_of(const RunFiles& rf) const;
  std::string training_of(const RunFiles& rf) const;
  std::vector<std::size_t> stages_of(std::size_t r) const;
  bool merge_manifest_into(const fs::path& folder);
  bool publish(std::size_t r);
  nlohmann::json committed_record(const fs::path& folder, const RunFiles& rf, bool train);
  bool resolve_committed();
  // Running the stages.
  bool start(std::size_t i, bool& skipped);
  bool reap();
  void run_stages();
  int finish();

  const ReproduceConfig* args;
  TrainingBudget budget;
  std::vector<TableRow> rows;
  fs::path out, stages_dir, scenes, cache, val, test;
  std::vector<Stage> plan;
  std::vector<RunFiles> runs;
  std::string kind;  // the table
  std::pair<int, int> shard{0, 1};
  bool partial = false;  // --prepare-only or --shard: no tables
  fs::path main_manifest, manifest_file;
  nlohmann::json manifest;
  Clock::time_point started;
  std::map<pid_t, Running> running;
  std::optional<std::string> failure;
  bool interrupted = false;
  double invocation_cpu_s = 0;  // CPU time of the commands this invocation ran
  bool ran_work = false;        // this invocation started a stage other than the tables
  bool with_results = false;
  bool resolved = false;
  std::map<std::size_t, nlohmann::json> run_keys;  // run index -> its key
};

}  // namespace datnav::reproduction
