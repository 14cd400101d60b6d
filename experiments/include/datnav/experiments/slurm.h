// Slurm job arrays of a datnav command (what `datnav submit` writes): one
// array task per --shard i/N, a merge job that waits for all of them
// (afterok), for reproduce a preparation job (--prepare-only) the array
// waits for, and submit.sh, which submits them in that order.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "datnav/base/expected.h"

namespace datnav {

// The wrapped command and how it is sharded.
struct SlurmCommand {
  std::string name;                       // eval | cache | reproduce
  std::vector<std::string> local_inputs;  // options naming inputs a node may copy
  std::string workers_option;             // its parallelism (--workers, --jobs, --parallel)
  bool prepare = false;                   // a --prepare-only job runs before the array
  bool quiet = true;                      // has --quiet (no progress bars in the logs)
  int default_workers = 1;                // workers_option's default
};

// The sbatch settings of every job.
struct SlurmOptions {
  int shards = 0;  // array tasks (>= 1)
  std::string partition;
  std::string time;
  int cpus_per_task = 0;                    // 0: the command's workers_option, else its default
  std::string mem;                          // of the array tasks and the preparation job
  std::vector<std::string> sbatch_options;  // further #SBATCH lines, as given
  std::string scripts;                      // folder (default: OUT.slurm)
  std::string datnav;       // executable on the nodes (default: $DATNAV_EXECUTABLE, else this one)
  bool node_local = false;  // copy local_inputs to the node's disk in each task
};

// "--opt=value" becomes "--opt", "value"; everything else is kept as given.
std::vector<std::string> split_equals(const std::vector<std::string>& args);

// `word` quoted for bash when it needs it ('...' with every ' closed, escaped, reopened).
std::string shell_quote(const std::string& word);

// The command's arguments (split_equals'd) checked against what submit sets
// itself (--shard, --quiet, --prepare-only, --dry-run), --out and
// --node-local; the message names the problem.
Expected<bool> check_slurm_args(const SlurmCommand& command, const SlurmOptions& options,
                                const std::vector<std::string>& args);

struct SlurmScripts {
  std::string folder;   // absolute; logs/ inside it
  std::string prepare;  // path of prepare.sbatch ("" without one)
  std::string array;    // array.sbatch
  std::string merge;    // merge.sbatch
  std::string submit;   // submit.sh
  std::vector<std::pair<std::string, std::string>> files;  // (path, text), in writing order
};

// The scripts' texts for `args` (already checked) run from `cwd` with the
// executable `datnav`; `written_on` is the date their header gives.
SlurmScripts slurm_scripts(const SlurmCommand& command, const SlurmOptions& options,
                           const std::vector<std::string>& args, const std::string& cwd,
                           const std::string& datnav, const std::string& written_on);

// Resolves the scripts folder, the executable and the working folder, checks
// that an eval's --out does not exist yet, and writes the scripts (each
// atomically, executable) and the logs folder.
Expected<SlurmScripts> write_slurm_scripts(const SlurmCommand& command, const SlurmOptions& options,
                                           const std::vector<std::string>& args);

}  // namespace datnav
