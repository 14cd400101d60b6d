#include "datnav/experiments/slurm.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace datnav {
namespace {

namespace fs = std::filesystem;

// The value after `option` in `args`, or "" when absent.
std::string value_of(const std::vector<std::string>& args, const std::string& option) {
  for (std::size_t i = 0; i + 1 < args.size(); ++i)
    if (args[i] == option) return args[i + 1];
  return {};
}

bool has(const std::vector<std::string>& args, const std::string& option) {
  return std::find(args.begin(), args.end(), option) != args.end();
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

// What the texts share: the command, its settings and where things are.
struct ScriptContext {
  const SlurmCommand& command;
  const SlurmOptions& options;
  const std::vector<std::string>& args;
  std::string what;  // "datnav submit NAME"
  fs::path cwd, scripts;
  std::string datnav, written_on, n;
  int cpus = 1;
};

// The lines every job script but the array starts with.
void job_header(const ScriptContext& c, std::ostream& o, const std::string& purpose,
                const std::string& suffix, int job_cpus, bool with_mem) {
  o << "#!/bin/bash\n"
    << "# Written by `" << c.what << "` on " << c.written_on << ".\n"
    << "# " << purpose << "\n"
    << "#SBATCH --job-name=datnav-" << c.command.name << "-" << suffix << "\n"
    << "#SBATCH --chdir=" << c.cwd.string() << "\n"
    << "#SBATCH --output=" << (c.scripts / "logs" / (suffix + ".log")).string() << "\n"
    << "#SBATCH --cpus-per-task=" << job_cpus << "\n";
  if (!c.options.partition.empty()) o << "#SBATCH --partition=" << c.options.partition << "\n";
  if (!c.options.time.empty()) o << "#SBATCH --time=" << c.options.time << "\n";
  if (with_mem && !c.options.mem.empty()) o << "#SBATCH --mem=" << c.options.mem << "\n";
  for (const std::string& line : c.options.sbatch_options) o << "#SBATCH " << line << "\n";
}

// The shards' --out (eval: one file per shard; else the shared folder) and the merge lines.
std::pair<std::string, std::string> shard_out_and_merge(const ScriptContext& c) {
  const std::string out = value_of(c.args, "--out");
  std::string task_out;
  std::ostringstream merge;
  if (c.command.name == "eval") {
    const fs::path o(out);
    const std::string shard_stem = (o.parent_path() / o.stem()).string() + ".shard-";
    task_out =
        shell_quote(shard_stem) + "\"$i\"" + shell_quote("-of-" + c.n + o.extension().string());
    merge << "shards=()\nfor i in $(seq 0 " << c.options.shards - 1 << "); do shards+=("
          << shell_quote(shard_stem) << "\"$i\""
          << shell_quote("-of-" + c.n + o.extension().string()) << "); done\n";
    merge << "\"$DATNAV\" metrics \"${shards[@]}\" | tee "
          << shell_quote((o.parent_path() / o.stem()).string() + ".metrics.txt") << "\n";
    merge << "\"$DATNAV\" metrics \"${shards[@]}\" --json > "
          << shell_quote((o.parent_path() / o.stem()).string() + ".metrics.json") << "\n";
  } else {
    task_out = shell_quote(out);
    // Every scene is cached by exactly one task; the same command without a
    // shard finds them all complete (and says so) or caches what is missing.
    // reproduce: the same command finds every row and seed done and writes the tables.
    merge << "\"$DATNAV\" " << c.command.name;
    for (const std::string& a : c.args) merge << " " << shell_quote(a);
    merge << (c.command.quiet ? " --quiet\n" : "\n");
  }
  return {task_out, merge.str()};
}

// array.sbatch: task i runs the command with --shard i/N.
std::string array_script(const ScriptContext& c, const std::string& task_out) {
  const SlurmOptions& o = c.options;
  std::vector<std::string> run_args;
  for (std::size_t i = 0; i < c.args.size(); ++i) {
    if (c.args[i] == "--out" && i + 1 < c.args.size()) {
      ++i;
      continue;
    }
    run_args.push_back(c.args[i]);
  }
  std::ostringstream task;
  task << "#!/bin/bash\n"
       << "# Written by `" << c.what << "` on " << c.written_on << ".\n"
       << "# One array task per shard; merge.sbatch runs once all of them succeeded.\n"
       << "#SBATCH --job-name=datnav-" << c.command.name << "\n"
       << "#SBATCH --array=0-" << o.shards - 1 << "\n"
       << "#SBATCH --chdir=" << c.cwd.string() << "\n"
       << "#SBATCH --output=" << (c.scripts / "logs" / "shard-%a.log").string() << "\n"
       << "#SBATCH --cpus-per-task=" << c.cpus << "\n";
  if (!o.partition.empty()) task << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.time.empty()) task << "#SBATCH --time=" << o.time << "\n";
  if (!o.mem.empty()) task << "#SBATCH --mem=" << o.mem << "\n";
  for (const std::string& line : o.sbatch_options) task << "#SBATCH " << line << "\n";
  task << "set -euo pipefail\n"
       << "i=${SLURM_ARRAY_TASK_ID:?run this script with sbatch}\n"
       << "DATNAV=" << shell_quote(c.datnav) << "\n"
       << "export LP_NUM_THREADS=${LP_NUM_THREADS:-1}\n";
  if (o.node_local) {
    task << "# Inputs copied to the node's local disk first, removed when the task ends.\n"
         << "node_dir=\"${SLURM_TMPDIR:-${TMPDIR:-/tmp}}/datnav-${SLURM_ARRAY_JOB_ID:-0}-$i\"\n"
         << "mkdir -p \"$node_dir\"\ntrap 'rm -rf \"$node_dir\"' EXIT\n";
    int copied = 0;
    const auto& inputs = c.command.local_inputs;
    for (std::size_t i = 0; i + 1 < run_args.size(); ++i) {
      if (std::find(inputs.begin(), inputs.end(), run_args[i]) == inputs.end()) continue;
      const std::string local = "$node_dir/" + std::to_string(copied++) + "-" +
                                fs::path(run_args[i + 1]).filename().string();
      task << "cp -a -- " << shell_quote(run_args[i + 1]) << " \"" << local << "\"\n";
      run_args[i + 1] = "\x01" + local;  // marked: written in double quotes below
    }
  }
  task << "\"$DATNAV\" " << c.command.name;
  for (const std::string& a : run_args)
    task << " " << (a.rfind('\x01', 0) == 0 ? "\"" + a.substr(1) + "\"" : shell_quote(a));
  task << " --shard \"$i/" << c.n << "\" --out " << task_out;
  if (c.command.name == "eval") task << " --resume";  // a requeued task goes on where it stopped
  task << (c.command.quiet ? " --quiet\n" : "\n");
  return task.str();
}

// submit.sh: the preparation (if any), the array after it, the merge after the array.
std::string chain_script(const ScriptContext& c, const SlurmScripts& s) {
  const bool prepare = c.command.prepare;
  std::ostringstream chain;
  chain << "#!/bin/bash\n"
        << "# Submits " << (prepare ? "the preparation, " : "")
        << "the array and its merge job: bash " << shell_quote(s.submit) << "\nset -euo pipefail\n";
  if (prepare) {
    chain << "prepare=$(sbatch --parsable " << shell_quote(s.prepare) << ")\n"
          << "prepare=${prepare%%;*}\n"
          << "array=$(sbatch --parsable --dependency=afterok:$prepare " << shell_quote(s.array)
          << ")\n";
  } else {
    chain << "array=$(sbatch --parsable " << shell_quote(s.array) << ")\n";
  }
  chain << "array=${array%%;*}\n"
        << "merge=$(sbatch --parsable --dependency=afterok:$array " << shell_quote(s.merge) << ")\n"
        << "merge=${merge%%;*}\n"
        << "echo \"submitted " << (prepare ? "preparation job $prepare, " : "")
        << "array job $array (" << c.n << " tasks) and merge job $merge; logs in "
        << (c.scripts / "logs").string() << "\"\n";
  return chain.str();
}

// Where the scripts go: --scripts, or OUT.slurm beside the command's --out.
fs::path scripts_folder(const SlurmOptions& options, const std::string& out) {
  return fs::absolute(options.scripts.empty() ? fs::path(out + ".slurm")
                                              : fs::path(options.scripts));
}

}  // namespace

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

std::string shell_quote(const std::string& word) {
  if (!word.empty() && std::all_of(word.begin(), word.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("/._-=:,+@%", c);
      }))
    return word;
  std::string out = "'";
  for (char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

Expected<bool> check_slurm_args(const SlurmCommand& command, const SlurmOptions& options,
                                const std::vector<std::string>& args) {
  const std::string what = "datnav submit " + command.name;
  if (command.prepare && options.node_local)
    return make_error(what,
                      "--node-local is not possible: every job of a reproduction shares its "
                      "--out folder");
  for (const char* own : {"--shard", "--quiet", "--prepare-only", "--dry-run"}) {
    if (has(args, own))
      return make_error(what, std::string(own) + " is set for each " +
                                  (std::string(own) == "--shard" ? "array task" : "job") +
                                  " by submit; leave it out of the command");
  }
  if (value_of(args, "--out").empty()) return make_error(what, "the command needs --out");
  return true;
}

SlurmScripts slurm_scripts(const SlurmCommand& command, const SlurmOptions& options,
                           const std::vector<std::string>& args, const std::string& cwd,
                           const std::string& datnav, const std::string& written_on) {
  const std::string out = value_of(args, "--out");
  ScriptContext c{command, options, args,       "datnav submit " + command.name, fs::path(cwd),
                  {},      datnav,  written_on, std::to_string(options.shards)};
  c.scripts = scripts_folder(options, out);
  c.cpus = options.cpus_per_task;
  if (c.cpus == 0) {
    const std::string workers = value_of(args, command.workers_option);
    c.cpus = workers.empty() ? command.default_workers : std::max(1, std::atoi(workers.c_str()));
  }
  SlurmScripts s;
  s.folder = c.scripts.string();
  s.array = (c.scripts / "array.sbatch").string();
  s.merge = (c.scripts / "merge.sbatch").string();
  s.submit = (c.scripts / "submit.sh").string();
  if (command.prepare) s.prepare = (c.scripts / "prepare.sbatch").string();

  const auto [task_out, merge] = shard_out_and_merge(c);
  std::ostringstream merge_script;
  job_header(c, merge_script,
             "Runs after every task of the array succeeded (sbatch --dependency=afterok).", "merge",
             command.name == "eval" ? 1 : c.cpus, false);
  merge_script << "set -euo pipefail\nDATNAV=" << shell_quote(datnav) << "\n" << merge;
  if (command.prepare) {
    std::ostringstream prepare;
    job_header(c, prepare,
               "The stages every array task shares; the array starts when it succeeded.", "prepare",
               c.cpus, true);
    prepare << "set -euo pipefail\nDATNAV=" << shell_quote(datnav) << "\n"
            << "export LP_NUM_THREADS=${LP_NUM_THREADS:-1}\n"
            << "\"$DATNAV\" " << command.name;
    for (const std::string& a : args) prepare << " " << shell_quote(a);
    prepare << " --prepare-only\n";
    s.files.emplace_back(s.prepare, prepare.str());
  }
  s.files.emplace_back(s.array, array_script(c, task_out));
  s.files.emplace_back(s.merge, merge_script.str());
  s.files.emplace_back(s.submit, chain_script(c, s));
  return s;
}

Expected<SlurmScripts> write_slurm_scripts(const SlurmCommand& command, const SlurmOptions& options,
                                           const std::vector<std::string>& args) {
  const std::string out = value_of(args, "--out");
  if (command.name == "eval" && fs::exists(out))
    return make_error(out, "already exists; the shards are written beside it, as " +
                               fs::path(out).stem().string() + ".shard-I-of-N" +
                               fs::path(out).extension().string());
  std::error_code ec;
  const fs::path cwd = fs::current_path(ec);
  const fs::path scripts = scripts_folder(options, out);
  fs::create_directories(scripts / "logs", ec);
  if (ec) return make_error(scripts.string(), "cannot be created: " + ec.message());
  std::string datnav = options.datnav;
  if (const char* front = std::getenv("DATNAV_EXECUTABLE"); datnav.empty() && front && *front)
    datnav = front;  // the front end (frontend.cpp), which picks the back end per command
  if (datnav.empty()) {
    datnav = fs::read_symlink("/proc/self/exe", ec).string();
    if (ec)
      return make_error("", "cannot find this executable's path (/proc/self/exe); give --datnav");
  }
  SlurmScripts s = slurm_scripts(command, options, args, cwd.string(), datnav, now_text());
  const auto exe = fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                   fs::perms::others_read | fs::perms::others_exec;
  for (const auto& [path, text] : s.files) {
    if (auto written = write_script(path, text, exe); !written) return written.error();
  }
  return s;
}

}  // namespace datnav
