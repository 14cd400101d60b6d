// submit: Slurm job arrays for eval, cache and reproduce. One array task per
// --shard i/N, and a job that waits for all of them (afterok) to merge the
// shards. reproduce gets a first job as well (--prepare-only: scenes,
// episodes, cache) that the array waits for. The scripts are written by
// datnav_experiments (slurm.h); this file holds the flags, the check of the
// wrapped command's arguments by its own parser, and --now.

#include <sys/wait.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "datnav/base/expected.h"
#include "datnav/experiments/slurm.h"

namespace datnav::cli {
namespace {

struct SubmitArgs {
  int shards = 0;
  bool now = false;
  SlurmOptions slurm;
};

// What differs between the wrapped commands: their sharding, and their options.
struct Wrapped {
  SlurmCommand command;
  Runner (*add)(CLI::App&);  // its options, to check the arguments here
};

// reproduce's options, registered by the LibTorch back end (main.cpp).
Runner (*g_add_reproduce)(CLI::App&) = nullptr;

// The wrapped command's arguments, checked by its own parser as array task 0
// would run them: a typo fails here, not on the cluster.
Expected<bool> check_arguments(const Wrapped& wrapped, std::vector<std::string> args) {
  CLI::App probe{"datnav"};
  probe.require_subcommand(1);
  // Kept until the parse is done: it owns the config the options write into
  // (dropping it at once was a heap-use-after-free, found by tools/sanitize.sh).
  const Runner runner = wrapped.add(probe);
  args.insert(args.begin(), wrapped.command.name);
  std::reverse(args.begin(), args.end());  // CLI11 parses a reversed vector
  try {
    probe.parse(args);
  } catch (const CLI::ParseError& e) {
    return make_error("datnav submit " + wrapped.command.name, e.what());
  }
  return true;
}

// Runs `command` through the shell; its stdout, or an error with its exit status.
Expected<std::string> capture(const std::string& command) {
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return make_error(command, "cannot be run");
  std::string out;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe)) out += buffer;
  const int status = pclose(pipe);
  if (status != 0) {
    return make_error(command, "failed (exit " +
                                   std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                                   ")" + (out.empty() ? "" : ": " + out));
  }
  while (!out.empty() && std::isspace(static_cast<unsigned char>(out.back()))) out.pop_back();
  return out;
}

int submit(const Wrapped& wrapped, const SubmitArgs& submit, std::vector<std::string> args) {
  const SlurmCommand& command = wrapped.command;
  const std::string what = "datnav submit " + command.name;
  if (submit.shards < 1) return fail(what + ": --shards N (N >= 1) is required");
  if (!wrapped.add)
    return fail(what + ": needs the LibTorch build of datnav (this one was built without it)");
  args = split_equals(args);
  SlurmOptions options = submit.slurm;
  options.shards = submit.shards;
  if (auto checked = check_slurm_args(command, options, args); !checked)
    return fail(checked.error().message);
  {
    std::vector<std::string> probe = args;
    probe.insert(probe.end(), {"--shard", "0/" + std::to_string(submit.shards)});
    if (auto checked = check_arguments(wrapped, probe); !checked)
      return fail(checked.error().message);
  }
  auto scripts = write_slurm_scripts(command, options, args);
  if (!scripts) return fail(scripts.error().message);
  if (!submit.now) {
    std::cout << "wrote " << (command.prepare ? scripts->prepare + ", " : "") << scripts->array
              << " (" << submit.shards << " array tasks) and " << scripts->merge
              << "\nsubmit them with: bash " << shell_quote(scripts->submit) << "\n";
    return 0;
  }
  auto submitted = capture("bash " + shell_quote(scripts->submit));
  if (!submitted) return fail(submitted.error().message);
  std::cout << *submitted << "\n";
  return 0;
}

Runner add_wrapped(CLI::App& parent, const Wrapped& wrapped, const std::string& description) {
  auto* command = parent.add_subcommand(wrapped.command.name, description);
  command->allow_extras();
  auto args = std::make_shared<SubmitArgs>();
  command->add_option("--shards", args->shards, "Array tasks: task i runs --shard i/N")
      ->check(CLI::Range(1, 100000));
  command->add_option("--partition", args->slurm.partition, "sbatch --partition of every job");
  command->add_option("--time", args->slurm.time,
                      "sbatch --time limit of every job (e.g. 2:00:00)");
  command->add_option("--mem", args->slurm.mem, "sbatch --mem of each array task (e.g. 8G)");
  command
      ->add_option("--cpus-per-task", args->slurm.cpus_per_task,
                   "CPUs per array task (default: the command's " + wrapped.command.workers_option +
                       ", else 1)")
      ->check(CLI::Range(1, 1024));
  command
      ->add_option("--sbatch", args->slurm.sbatch_options,
                   "Any other #SBATCH line for every job, e.g. --sbatch=--account=nav "
                   "(once per line)")
      ->allow_extra_args(false);
  command->add_option("--scripts", args->slurm.scripts,
                      "Folder for the scripts and logs (default: OUT.slurm beside --out)");
  command->add_option("--datnav", args->slurm.datnav,
                      "datnav executable on the nodes (default: this one, by absolute path)");
  command->add_flag("--node-local", args->slurm.node_local,
                    "Copy the inputs to the node's local disk ($SLURM_TMPDIR, $TMPDIR or /tmp) "
                    "in each task instead of reading them from shared storage");
  command->add_flag("--now", args->now, "Submit with sbatch at once (else print how)");
  return [command, args, wrapped]() { return submit(wrapped, *args, command->remaining()); };
}

}  // namespace

void enable_submit_reproduce(Runner (*add_reproduce)(CLI::App&)) {
  g_add_reproduce = add_reproduce;
}

Runner add_submit(CLI::App& app) {
  auto* command = app.add_subcommand(
      "submit",
      "Write (and with --now submit) a Slurm job array for eval, cache or reproduce: array task "
      "i runs the command with --shard i/N, and a job that starts when every task succeeded "
      "merges the shards (eval: metrics of all shards into OUT.metrics.txt and .json; cache: "
      "the same command again, which finds every scene complete; reproduce: the same command "
      "again, which writes the tables). reproduce starts with a job of its own that prepares "
      "the scenes, episodes and cache (--prepare-only). Give the command's own options after "
      "the submit options, e.g. datnav submit eval --shards 8 --time 1:00:00 --scenes lib "
      "--episodes test.json.gz --agent random --out random.jsonl");
  command->require_subcommand(1);
  static const Wrapped eval{{"eval", {"--scenes", "--cache", "--episodes"}, "--workers"}, add_eval};
  static const Wrapped cache{{"cache", {"--scenes"}, "--jobs"}, add_cache};
  static const Wrapped reproduce{{"reproduce", {}, "--parallel", true, false, 2}, g_add_reproduce};
  Runner run_eval = add_wrapped(
      *command, eval,
      "Evaluate in N shards, then merge the metrics. The options below are submit's; give eval's "
      "own options as well (datnav eval --help), all but --shard and --quiet");
  Runner run_cache = add_wrapped(
      *command, cache,
      "Cache scenes in N shards into one --out. The options below are submit's; give cache's own "
      "options as well (datnav cache --help), all but --shard and --quiet");
  Runner run_reproduce = add_wrapped(
      *command, reproduce,
      "Reproduce a table on a cluster: a preparation job (scenes, episodes, cache), then the "
      "rows x seeds in N array tasks, then the tables. The options below are submit's; give "
      "reproduce's own options as well (datnav reproduce --help), all but --shard, "
      "--prepare-only and --dry-run");
  auto* eval_command = command->get_subcommand("eval");
  auto* cache_command = command->get_subcommand("cache");
  return [eval_command, cache_command, run_eval, run_cache, run_reproduce]() {
    return eval_command->parsed()    ? run_eval()
           : cache_command->parsed() ? run_cache()
                                     : run_reproduce();
  };
}

}  // namespace datnav::cli
