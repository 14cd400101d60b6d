// submit: Slurm job arrays for eval, cache and reproduce. One array task per
// --shard i/N, and a job that waits for all of them (afterok) to merge the
// shards. reproduce gets a first job as well (--prepare-only: scenes,
// episodes, cache) that the array waits for.

#include <unistd.h>

#include <sys/wait.h>
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "datnav/base/expected.h"

namespace datnav::cli {
namespace {

namespace fs = std::filesystem;

struct SubmitArgs {
  int shards = 0;
  std::string partition;
  std::string time;
  int cpus_per_task = 0;  // 0: the wrapped command's --workers / --jobs, else 1
  std::string mem;
  std::vector<std::string> sbatch_options;
  std::string scripts;  // default: OUT.slurm
  std::string datnav;   // default: this executable
  bool node_local = false;
  bool now = false;
};

// What differs between the wrapped commands.
struct Wrapped {
  std::string name;                       // eval | cache | reproduce
  Runner (*add)(CLI::App&);               // its options, to check the arguments here
  std::vector<std::string> local_inputs;  // options naming inputs a node may copy
  std::string workers_option;             // its parallelism
  bool prepare = false;                   // a --prepare-only job runs before the array
  bool quiet = true;                      // has --quiet (no progress bars in the logs)
  int default_workers = 1;                // workers_option's default
};

// reproduce's options, registered by the LibTorch back end (main.cpp).
Runner (*g_add_reproduce)(CLI::App&) = nullptr;

// "'...'" with every ' closed, escaped and reopened: safe in bash.
std::string quote(const std::string& word) {
  if (!word.empty() && std::all_of(word.begin(), word.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("/._-=:,+@%", c);
      }))
    return word;
  std::string out = "'";
  for (char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// "--opt=value" becomes "--opt", "value"; everything else is kept as given.
std::vector<std::string> split_equals(const std::vector<std::string>& args) {
  std::vector<std::string> out;
  for (const std::string& a : args) {
    const auto eq = a.find('=');
    if (a.rfind("--", 0) == 0 && eq != std::string::npos) {
      out.push_back(a.substr(0, eq));
      out.push_back(a.substr(eq + 1));
    } else {
      out.push_back(a);
    }
  }
  return out;
}

// The value after `option` in `args`, or "" when absent.
std::string value_of(const std::vector<std::string>& args, const std::string& option) {
  for (std::size_t i = 0; i + 1 < args.size(); ++i)
    if (args[i] == option) return args[i + 1];
  return {};
}

bool has(const std::vector<std::string>& args, const std::string& option) {
  return std::find(args.begin(), args.end(), option) != args.end();
}

// The wrapped command's arguments, checked by its own parser as array task 0
// would run them: a typo fails here, not on the cluster.
Expected<bool> check_arguments(const Wrapped& wrapped, std::vector<std::string> args) {
  CLI::App probe{"datnav"};
  probe.require_subcommand(1);
  // Kept until the parse is done: it owns the config the options write into
  // (dropping it at once was a heap-use-after-free, found by tools/sanitize.sh).
  const Runner runner = wrapped.add(probe);
  args.insert(args.begin(), wrapped.name);
  std::reverse(args.begin(), args.end());  // CLI11 parses a reversed vector
  try {
    probe.parse(args);
  } catch (const CLI::ParseError& e) {
    return make_error("datnav submit " + wrapped.name, e.what());
  }
  return true;
}

std::string now_text() {
  const std::time_t t = std::time(nullptr);
  char buffer[64];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%d %H:%M:%S %Z", std::localtime(&t));
  return buffer;
}

// Writes `text` to `path` (mode `mode`), checked; a message naming the file on failure.
Expected<bool> write_script(const fs::path& path, const std::string& text, fs::perms mode) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      return make_error(path.string(), "cannot be written");
    }
  }
  std::error_code ec;
  fs::permissions(tmp, mode, ec);
  if (!ec) fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    return make_error(path.string(), "cannot be written: " + ec.message());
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
  const std::string what = "datnav submit " + wrapped.name;
  if (submit.shards < 1) return fail(what + ": --shards N (N >= 1) is required");
  if (!wrapped.add)
    return fail(what + ": needs the LibTorch build of datnav (this one was built without it)");
  args = split_equals(args);
  if (wrapped.prepare && submit.node_local)
    return fail(what +
                ": --node-local is not possible: every job of a reproduction shares its "
                "--out folder");
  for (const char* own : {"--shard", "--quiet", "--prepare-only", "--dry-run"}) {
    if (has(args, own))
      return fail(what + ": " + own + " is set for each " +
                  (std::string(own) == "--shard" ? "array task" : "job") +
                  " by submit; leave it out of the command");
  }
  const std::string out = value_of(args, "--out");
  if (out.empty()) return fail(what + ": the command needs --out");
  {
    std::vector<std::string> probe = args;
    probe.insert(probe.end(), {"--shard", "0/" + std::to_string(submit.shards)});
    if (auto checked = check_arguments(wrapped, probe); !checked)
      return fail(checked.error().message);
  }
  if (wrapped.name == "eval" && fs::exists(out))
    return fail(out + ": already exists; the shards are written beside it, as " +
                fs::path(out).stem().string() + ".shard-I-of-N" +
                fs::path(out).extension().string());

  std::error_code ec;
  const fs::path cwd = fs::current_path(ec);
  const fs::path scripts =
      fs::absolute(submit.scripts.empty() ? fs::path(out + ".slurm") : fs::path(submit.scripts));
  fs::create_directories(scripts / "logs", ec);
  if (ec) return fail(scripts.string() + ": cannot be created: " + ec.message());
  std::string datnav = submit.datnav;
  if (const char* front = std::getenv("DATNAV_EXECUTABLE"); datnav.empty() && front && *front)
    datnav = front;  // the front end (frontend.cpp), which picks the back end per command
  if (datnav.empty()) {
    datnav = fs::read_symlink("/proc/self/exe", ec).string();
    if (ec) return fail("cannot find this executable's path (/proc/self/exe); give --datnav");
  }
  int cpus = submit.cpus_per_task;
  if (cpus == 0) {
    const std::string workers = value_of(args, wrapped.workers_option);
    cpus = workers.empty() ? wrapped.default_workers : std::max(1, std::atoi(workers.c_str()));
  }
  const std::string n = std::to_string(submit.shards);

  // The shards' outputs and the merge.
  std::string task_out;
  std::vector<std::string> task_args;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--out" && i + 1 < args.size()) {
      ++i;
      continue;
    }
    task_args.push_back(args[i]);
  }
  std::ostringstream merge;
  if (wrapped.name == "eval") {
    const fs::path o(out);
    const std::string shard_stem = (o.parent_path() / o.stem()).string() + ".shard-";
    task_out = quote(shard_stem) + "\"$i\"" + quote("-of-" + n + o.extension().string());
    merge << "shards=()\nfor i in $(seq 0 " << submit.shards - 1 << "); do shards+=("
          << quote(shard_stem) << "\"$i\"" << quote("-of-" + n + o.extension().string())
          << "); done\n";
    merge << "\"$DATNAV\" metrics \"${shards[@]}\" | tee "
          << quote((o.parent_path() / o.stem()).string() + ".metrics.txt") << "\n";
    merge << "\"$DATNAV\" metrics \"${shards[@]}\" --json > "
          << quote((o.parent_path() / o.stem()).string() + ".metrics.json") << "\n";
  } else {
    task_out = quote(out);
    // Every scene is cached by exactly one task; the same command without a
    // shard finds them all complete (and says so) or caches what is missing.
    // reproduce: the same command finds every row and seed done and writes the tables.
    merge << "\"$DATNAV\" " << wrapped.name;
    for (const std::string& a : args) merge << " " << quote(a);
    merge << (wrapped.quiet ? " --quiet\n" : "\n");
  }

  // The array task.
  std::ostringstream task;
  task << "#!/bin/bash\n"
       << "# Written by `" << what << "` on " << now_text() << ".\n"
       << "# One array task per shard; merge.sbatch runs once all of them succeeded.\n"
       << "#SBATCH --job-name=datnav-" << wrapped.name << "\n"
       << "#SBATCH --array=0-" << submit.shards - 1 << "\n"
       << "#SBATCH --chdir=" << cwd.string() << "\n"
       << "#SBATCH --output=" << (scripts / "logs" / "shard-%a.log").string() << "\n"
       << "#SBATCH --cpus-per-task=" << cpus << "\n";
  if (!submit.partition.empty()) task << "#SBATCH --partition=" << submit.partition << "\n";
  if (!submit.time.empty()) task << "#SBATCH --time=" << submit.time << "\n";
  if (!submit.mem.empty()) task << "#SBATCH --mem=" << submit.mem << "\n";
  for (const std::string& o : submit.sbatch_options) task << "#SBATCH " << o << "\n";
  task << "set -euo pipefail\n"
       << "i=${SLURM_ARRAY_TASK_ID:?run this script with sbatch}\n"
       << "DATNAV=" << quote(datnav) << "\n"
       << "export LP_NUM_THREADS=${LP_NUM_THREADS:-1}\n";
  std::vector<std::string> run_args = task_args;
  if (submit.node_local) {
    task << "# Inputs copied to the node's local disk first, removed when the task ends.\n"
         << "node_dir=\"${SLURM_TMPDIR:-${TMPDIR:-/tmp}}/datnav-${SLURM_ARRAY_JOB_ID:-0}-$i\"\n"
         << "mkdir -p \"$node_dir\"\ntrap 'rm -rf \"$node_dir\"' EXIT\n";
    int copied = 0;
    for (std::size_t i = 0; i + 1 < run_args.size(); ++i) {
      if (std::find(wrapped.local_inputs.begin(), wrapped.local_inputs.end(), run_args[i]) ==
          wrapped.local_inputs.end())
        continue;
      const std::string local = "$node_dir/" + std::to_string(copied++) + "-" +
                                fs::path(run_args[i + 1]).filename().string();
      task << "cp -a -- " << quote(run_args[i + 1]) << " \"" << local << "\"\n";
      run_args[i + 1] = "\x01" + local;  // marked: written in double quotes below
    }
  }
  task << "\"$DATNAV\" " << wrapped.name;
  for (const std::string& a : run_args)
    task << " " << (a.rfind('\x01', 0) == 0 ? "\"" + a.substr(1) + "\"" : quote(a));
  task << " --shard \"$i/" << n << "\" --out " << task_out;
  if (wrapped.name == "eval") task << " --resume";  // a requeued task goes on where it stopped
  task << (wrapped.quiet ? " --quiet\n" : "\n");

  // The lines every job script but the array starts with.
  auto job_header = [&](std::ostream& o, const std::string& purpose, const std::string& suffix,
                        int job_cpus, bool with_mem) {
    o << "#!/bin/bash\n"
      << "# Written by `" << what << "` on " << now_text() << ".\n"
      << "# " << purpose << "\n"
      << "#SBATCH --job-name=datnav-" << wrapped.name << "-" << suffix << "\n"
      << "#SBATCH --chdir=" << cwd.string() << "\n"
      << "#SBATCH --output=" << (scripts / "logs" / (suffix + ".log")).string() << "\n"
      << "#SBATCH --cpus-per-task=" << job_cpus << "\n";
    if (!submit.partition.empty()) o << "#SBATCH --partition=" << submit.partition << "\n";
    if (!submit.time.empty()) o << "#SBATCH --time=" << submit.time << "\n";
    if (with_mem && !submit.mem.empty()) o << "#SBATCH --mem=" << submit.mem << "\n";
    for (const std::string& line : submit.sbatch_options) o << "#SBATCH " << line << "\n";
  };
  std::ostringstream merge_script;
  job_header(merge_script,
             "Runs after every task of the array succeeded (sbatch --dependency=afterok).", "merge",
             wrapped.name == "eval" ? 1 : cpus, false);
  merge_script << "set -euo pipefail\nDATNAV=" << quote(datnav) << "\n" << merge.str();

  const std::string array_path = (scripts / "array.sbatch").string();
  const std::string merge_path = (scripts / "merge.sbatch").string();
  const std::string prepare_path = (scripts / "prepare.sbatch").string();
  std::ostringstream prepare_script;
  if (wrapped.prepare) {
    job_header(prepare_script,
               "The stages every array task shares; the array starts when it succeeded.", "prepare",
               cpus, true);
    prepare_script << "set -euo pipefail\nDATNAV=" << quote(datnav) << "\n"
                   << "export LP_NUM_THREADS=${LP_NUM_THREADS:-1}\n"
                   << "\"$DATNAV\" " << wrapped.name;
    for (const std::string& a : args) prepare_script << " " << quote(a);
    prepare_script << " --prepare-only\n";
  }
  std::ostringstream chain;
  chain << "#!/bin/bash\n"
        << "# Submits " << (wrapped.prepare ? "the preparation, " : "")
        << "the array and its merge job: bash " << quote((scripts / "submit.sh").string())
        << "\nset -euo pipefail\n";
  if (wrapped.prepare) {
    chain << "prepare=$(sbatch --parsable " << quote(prepare_path) << ")\n"
          << "prepare=${prepare%%;*}\n"
          << "array=$(sbatch --parsable --dependency=afterok:$prepare " << quote(array_path)
          << ")\n";
  } else {
    chain << "array=$(sbatch --parsable " << quote(array_path) << ")\n";
  }
  chain << "array=${array%%;*}\n"
        << "merge=$(sbatch --parsable --dependency=afterok:$array " << quote(merge_path) << ")\n"
        << "merge=${merge%%;*}\n"
        << "echo \"submitted " << (wrapped.prepare ? "preparation job $prepare, " : "")
        << "array job $array (" << n << " tasks) and merge job $merge; logs in "
        << (scripts / "logs").string() << "\"\n";
  const auto exe = fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                   fs::perms::others_read | fs::perms::others_exec;
  std::vector<std::pair<std::string, std::string>> files = {
      {array_path, task.str()},
      {merge_path, merge_script.str()},
      {(scripts / "submit.sh").string(), chain.str()}};
  if (wrapped.prepare) files.insert(files.begin(), {prepare_path, prepare_script.str()});
  for (const auto& [path, text] : files) {
    if (auto written = write_script(path, text, exe); !written)
      return fail(written.error().message);
  }
  if (!submit.now) {
    std::cout << "wrote " << (wrapped.prepare ? prepare_path + ", " : "") << array_path << " (" << n
              << " array tasks) and " << merge_path << "\nsubmit them with: bash "
              << quote((scripts / "submit.sh").string()) << "\n";
    return 0;
  }
  auto submitted = capture("bash " + quote((scripts / "submit.sh").string()));
  if (!submitted) return fail(submitted.error().message);
  std::cout << *submitted << "\n";
  return 0;
}

Runner add_wrapped(CLI::App& parent, const Wrapped& wrapped, const std::string& description) {
  auto* command = parent.add_subcommand(wrapped.name, description);
  command->allow_extras();
  auto args = std::make_shared<SubmitArgs>();
  command->add_option("--shards", args->shards, "Array tasks: task i runs --shard i/N")
      ->check(CLI::Range(1, 100000));
  command->add_option("--partition", args->partition, "sbatch --partition of every job");
  command->add_option("--time", args->time, "sbatch --time limit of every job (e.g. 2:00:00)");
  command->add_option("--mem", args->mem, "sbatch --mem of each array task (e.g. 8G)");
  command
      ->add_option(
          "--cpus-per-task", args->cpus_per_task,
          "CPUs per array task (default: the command's " + wrapped.workers_option + ", else 1)")
      ->check(CLI::Range(1, 1024));
  command
      ->add_option("--sbatch", args->sbatch_options,
                   "Any other #SBATCH line for every job, e.g. --sbatch=--account=nav "
                   "(once per line)")
      ->allow_extra_args(false);
  command->add_option("--scripts", args->scripts,
                      "Folder for the scripts and logs (default: OUT.slurm beside --out)");
  command->add_option("--datnav", args->datnav,
                      "datnav executable on the nodes (default: this one, by absolute path)");
  command->add_flag("--node-local", args->node_local,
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
  static const Wrapped eval{"eval", add_eval, {"--scenes", "--cache", "--episodes"}, "--workers"};
  static const Wrapped cache{"cache", add_cache, {"--scenes"}, "--jobs"};
  static const Wrapped reproduce{"reproduce", g_add_reproduce, {}, "--parallel", true, false, 2};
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
