// One invocation of datnav reproduce (reproduction.h): the stages run in order,
// chains side by side (--parallel), the manifest and the committed records
// (--results) kept up to date as each stage ends.
#include "reproduction.h"

namespace datnav::reproduction {

std::atomic<bool> g_reproduce_stop{false};

namespace {
extern "C" void on_reproduce_interrupt(int) { g_reproduce_stop = true; }
}  // namespace

std::string quoted(const std::vector<std::string>& argv) {
  std::string line = "datnav";
  for (const auto& a : argv) {
    const bool plain = a.find_first_of(" \t'\"$\\*?;&|<>()") == std::string::npos && !a.empty();
    line += " " + (plain ? a : "'" + a + "'");
  }
  return line;
}

// Starts this executable with `argv` (stdout to `stdout_file`.tmp when given);
// returns the child's pid, or -1.
pid_t spawn_child(const std::vector<std::string>& argv, const fs::path& stdout_file) {
  std::vector<std::string> full = {"datnav"};
  full.insert(full.end(), argv.begin(), argv.end());
  std::vector<char*> pointers;
  pointers.reserve(full.size() + 1);
  for (auto& a : full) pointers.push_back(a.data());
  pointers.push_back(nullptr);
  const std::string tmp = stdout_file.empty() ? "" : stdout_file.string() + ".tmp";
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    std::cerr << "datnav: cannot start " << quoted(argv) << ": " << std::strerror(errno) << "\n";
    return -1;
  }
  if (pid == 0) {
    // The command dies with this process (kill -9 included): a rerun never
    // races an orphan on the same files.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);
    if (!tmp.empty()) {
      const int fd = open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd < 0 || dup2(fd, STDOUT_FILENO) < 0) _exit(127);
      close(fd);
    }
    execv("/proc/self/exe", pointers.data());
    _exit(127);
  }
  return pid;
}

// The exit code of a finished child (128 + signal when killed); its stdout
// file is renamed into place on success and removed otherwise.
int finish_child(int status, const fs::path& stdout_file) {
  int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  if (!stdout_file.empty()) {
    const std::string tmp = stdout_file.string() + ".tmp";
    std::error_code ec;
    if (code == 0) {
      fs::rename(tmp, stdout_file, ec);
      if (ec) {
        std::cerr << "datnav: " << stdout_file.string() << ": cannot write: " << ec.message()
                  << "\n";
        code = 1;
      }
    } else {
      fs::remove(tmp, ec);
    }
  }
  return code;
}

// Writes `text` to `file` atomically and checked (sim/file_io.h).
bool write_atomic(const fs::path& file, const std::string& text) {
  return write_file_atomic(file.string(), text).ok();
}

std::string read_first_line(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  return line;
}

int fail(const std::string& message) {
  std::cerr << "datnav: " << message << "\n";
  return 1;
}

int Reproduction::run() {
  budget = training_budget(args->budget);
  if (args->imitation_updates >= 0) budget.imitation_updates = args->imitation_updates;
  if (args->updates >= 0) budget.updates = args->updates;
  if (args->envs > 0) budget.envs = args->envs;
  if (args->rollout > 0) budget.rollout = args->rollout;
  if (args->val_every > 0) budget.val_every = args->val_every;
  if (auto code = choose_rows()) return *code;
  if (auto code = plan_stages()) return *code;
  if (auto code = select_stages()) return *code;

  if (args->dry_run) {
    for (const auto& stage : plan) {
      std::cout << quoted(stage.argv);
      if (!stage.stdout_file.empty()) std::cout << " > " << stage.stdout_file.string();
      std::cout << "\n";
    }
    return 0;
  }

  if (auto code = open_manifest()) return *code;

  // No SA_RESTART: waitpid() returns on the signal, so that it can be forwarded.
  struct sigaction action {};
  action.sa_handler = on_reproduce_interrupt;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  started = Clock::now();
  with_results = !args->results.empty();
  run_stages();
  return finish();
}

std::optional<int> Reproduction::open_manifest() {
  std::error_code ec;
  fs::create_directories(stages_dir, ec);
  fs::create_directories(out / "runs", ec);
  fs::create_directories(out / "results", ec);
  if (ec) return fail(out.string() + ": cannot create the output folders: " + ec.message());

  // The manifest keeps what earlier invocations recorded (wall times of skipped stages).
  // A shard keeps its records in a manifest of its own (the shards run at
  // the same time); the run without --shard merges them into manifest.json.
  main_manifest = out / "manifest.json";
  manifest_file = args->shard.empty() ? main_manifest
                                      : out / ("manifest.shard-" + std::to_string(shard.first) +
                                               "-of-" + std::to_string(shard.second) + ".json");
  if (manifest_file != main_manifest) {
    nlohmann::json shared;
    if (auto refused = load_manifest(main_manifest, shared)) return *refused;
  }
  if (auto refused = load_manifest(manifest_file, manifest)) return *refused;
  if (!partial) {
    // What the shards of a cluster run recorded, for the stages this folder
    // has no record of.
    std::vector<fs::path> shard_files;
    for (const auto& entry : fs::directory_iterator(out, ec)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind("manifest.shard-", 0) == 0 && entry.path().extension() == ".json")
        shard_files.push_back(entry.path());
    }
    std::sort(shard_files.begin(), shard_files.end());
    for (const fs::path& file : shard_files) {
      nlohmann::json part;
      if (auto refused = load_manifest(file, part)) return *refused;
      if (!part.contains("stages") || !part["stages"].is_object()) continue;
      if (!manifest.contains("stages")) manifest["stages"] = nlohmann::json::object();
      for (const auto& [name, record] : part["stages"].items()) {
        if (!manifest["stages"].contains(name) || !manifest["stages"][name].contains("wall_s"))
          manifest["stages"][name] = record;
      }
    }
  }
  manifest["table"] = kind;
  manifest["budget"] = args->budget;
  manifest["protocol"] = args->protocol;
  manifest["seeds"] = args->seeds;
  manifest["datnav_version"] = DATNAV_VERSION;
  manifest["budget_settings"] = {
      {"preset", budget.preset},   {"imitation_updates", budget.imitation_updates},
      {"updates", budget.updates}, {"envs", budget.envs},
      {"rollout", budget.rollout}, {"val_every", budget.val_every}};
  manifest["eval_seed_rule"] = "test evaluation of training seed s uses --seed 1000 + s";
  if (!manifest.contains("stages")) manifest["stages"] = nlohmann::json::object();
  return std::nullopt;
}

// Reads a manifest of this folder, refused when it is of another reproduction.
std::optional<int> Reproduction::load_manifest(const fs::path& file, nlohmann::json& into) {
  if (!fs::exists(file)) return std::nullopt;
  std::ifstream in(file);
  into = nlohmann::json::parse(in, nullptr, false);
  if (into.is_discarded() || !into.is_object()) {
    return fail(file.string() + ": not a reproduce manifest (remove it or choose another --out)");
  }
  const auto previous = into.value("table", kind);
  if (previous != kind || into.value("budget", args->budget) != args->budget ||
      into.value("protocol", args->protocol) != args->protocol) {
    return fail(file.string() + ": this folder holds a " + previous + " / " +
                into.value("budget", std::string("?")) + " / " +
                into.value("protocol", std::string("?")) +
                " reproduction; use another --out for --table " + kind + " --budget " +
                args->budget + " --protocol " + args->protocol);
  }
  return std::nullopt;
}

bool Reproduction::save_manifest() {
  if (!write_atomic(manifest_file, manifest.dump(2) + "\n")) {
    std::cerr << "datnav: " << manifest_file.string() << ": cannot write\n";
    return false;
  }
  return true;
}

std::vector<std::pair<std::string, std::string>> Reproduction::roles_of(const RunFiles* rf) const {
  std::vector<std::pair<std::string, std::string>> roles = {{scenes.string(), "$SCENES"},
                                                            {cache.string(), "$CACHE"},
                                                            {val.string(), "$VAL"},
                                                            {test.string(), "$TEST"}};
  if (rf) {
    roles.emplace_back(rf->dir.string(), "$RUN");
    roles.emplace_back(rf->results.string(), "$RESULTS");
  }
  return roles;
}

std::string Reproduction::name_of(const RunFiles& rf) const {
  return record_name(rf.variant, rf.seed, args->sample);
}

std::string Reproduction::training_of(const RunFiles& rf) const {
  return rf.variant.empty() ? std::string() : training_name(rf.variant, rf.seed);
}

std::vector<std::size_t> Reproduction::stages_of(std::size_t r) const {
  std::vector<std::size_t> mine;
  for (std::size_t k = 0; k < plan.size(); ++k)
    if (plan[k].chain == static_cast<int>(r + 1)) mine.push_back(k);
  return mine;
}

// The first folder's manifest.json: what it held, with this invocation's
// records of the stages that ran here (or are not there yet).
bool Reproduction::merge_manifest_into(const fs::path& folder) {
  nlohmann::json merged = nlohmann::json::object();
  if (std::ifstream in(folder / "manifest.json"); in) {
    merged = nlohmann::json::parse(in, nullptr, false);
    if (merged.is_discarded() || !merged.is_object()) merged = nlohmann::json::object();
  }
  for (const auto& [k, v] : manifest.items())
    if (k != "stages") merged[k] = v;
  if (!merged.contains("stages") || !merged["stages"].is_object())
    merged["stages"] = nlohmann::json::object();
  for (const auto& [name, record] : manifest["stages"].items()) {
    if (record.contains("exit") || record.contains("imported_from") ||
        !merged["stages"].contains(name))
      merged["stages"][name] = record;
  }
  return write_atomic(folder / "manifest.json", merged.dump(2) + "\n");
}

bool Reproduction::publish(std::size_t r) {
  const RunFiles& rf = runs[r];
  const fs::path folder = args->results.front();
  auto written = publish_run(folder.string(), name_of(rf), training_of(rf), rf.results.string(),
                             rf.dir.string(), run_keys[r]);
  if (!written) {
    failure = written.error().message;
    return false;
  }
  if (*written) std::cerr << "  " << name_of(rf) << ": written to " << folder.string() << "\n";
  if (!merge_manifest_into(folder)) {
    failure = (folder / "manifest.json").string() + ": cannot write";
    return false;
  }
  return true;
}

// What a committed manifest recorded of a run's train or test stage
// (found by its folders: the row's name may differ between tables).
nlohmann::json Reproduction::committed_record(const fs::path& folder, const RunFiles& rf,
                                              bool train) {
  std::ifstream in(folder / "manifest.json");
  const auto m = in ? nlohmann::json::parse(in, nullptr, false) : nlohmann::json();
  if (m.is_discarded() || !m.is_object() || !m.contains("stages")) return nlohmann::json();
  const std::string id = fs::path(rf.results).stem().string();
  const std::string needle = train ? "/runs/" + training_of(rf) + " " : "/results/" + id + ".jsonl";
  for (const auto& [name, record] : m["stages"].items()) {
    const std::string command = record.value("command", std::string());
    if (command.rfind(train ? "datnav train " : "datnav eval ", 0) == 0 &&
        command.find(needle) != std::string::npos)
      return record;
  }
  return nlohmann::json();
}

// Once the episodes exist: every run's key; runs committed with the same
// key are taken, runs done here before are written to the first folder.
bool Reproduction::resolve_committed() {
  resolved = true;
  auto library = library_digest(scenes.string());
  auto val_digest = content_digest(val.string());
  auto test_digest = content_digest(test.string());
  for (const auto* d : {&library, &val_digest, &test_digest}) {
    if (!*d) {
      failure = d->error().message;
      return false;
    }
  }
  const fs::path first = args->results.front();
  std::error_code ec;
  fs::create_directories(first, ec);
  const fs::path committed_test = first / "test.json.gz";
  if (fs::exists(committed_test)) {
    auto there = content_digest(committed_test.string());
    if (!there || *there != *test_digest) {
      failure = committed_test.string() + ": holds other test episodes than " + test.string() +
                " (another library or --per-type); give another first --results folder";
      return false;
    }
  } else {
    fs::copy_file(test, committed_test, ec);
    if (ec) {
      failure = committed_test.string() + ": cannot write: " + ec.message();
      return false;
    }
  }
  std::string cache_command;
  for (const auto& st : plan)
    if (st.name == "cache") cache_command = normalized_command(st.argv, roles_of(nullptr));
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const RunFiles& rf = runs[r];
    run_keys[r] = {
        {"format", "datnav-run-key/1"},
        {"library", *library},
        {"val_episodes", *val_digest},
        {"test_episodes", *test_digest},
        {"cache", cache_command},
        {"train", rf.train.empty() ? nlohmann::json()
                                   : nlohmann::json(normalized_command(rf.train, roles_of(&rf)))},
        {"test", normalized_command(rf.test, roles_of(&rf))},
        {"model_version",
         rf.variant.empty() ? nlohmann::json() : nlohmann::json(dat::kModelVersion)}};
    const auto mine = stages_of(r);
    if (mine.empty()) continue;
    bool done = true, same = true;
    for (std::size_t k : mine) {
      if (!fs::exists(plan[k].done)) {
        done = false;
        break;
      }
      std::string line = read_first_line(plan[k].done);
      if (const auto at = line.find(" --resume"); at != std::string::npos) line.erase(at, 9);
      same = same && line == quoted(plan[k].argv);
    }
    if (done) {
      // Finished here before: written to the first folder when its
      // markers are this plan's commands (not a run imported before).
      if (same && !publish(r)) return false;
      continue;
    }
    for (const auto& folder : args->results) {
      const CommittedRun c = find_committed_run(folder, name_of(rf), training_of(rf), run_keys[r]);
      if (c.state == CommittedRun::State::Differs) {
        std::cerr << "  " << name_of(rf) << ": " << folder
                  << " holds it under another configuration (" << c.why << "); it runs again\n";
        continue;
      }
      if (c.state == CommittedRun::State::Missing) continue;
      if (auto copied = import_run(c, rf.results.string(), rf.dir.string()); !copied) {
        failure = copied.error().message;
        return false;
      }
      for (std::size_t k : mine) {
        auto record = committed_record(folder, rf, plan[k].argv[0] == "train");
        if (!record.is_object()) record = nlohmann::json::object();
        record["imported_from"] = folder;
        record["command"] = quoted(plan[k].argv);
        manifest["stages"][plan[k].name] = record;
        if (!write_atomic(plan[k].done, "imported from " + folder + "\n")) {
          failure = plan[k].done.string() + ": cannot write";
          return false;
        }
      }
      std::cerr << "  " << name_of(rf) << ": taken from " << folder
                << " (committed with this configuration)\n";
      if (fs::path(folder) != first && !publish(r)) return false;
      break;
    }
  }
  return save_manifest();
}

// Starts stage i (or marks it done before); false when it could not start.
bool Reproduction::start(std::size_t i, bool& skipped) {
  const Stage& stage = plan[i];
  auto& record = manifest["stages"][stage.name];
  record["command"] =
      quoted(stage.argv) + (stage.stdout_file.empty() ? "" : " > " + stage.stdout_file.string());
  skipped = !stage.done.empty() && fs::exists(stage.done);
  if (skipped) {
    std::cerr << "[" << i + 1 << "/" << plan.size() << "] " << stage.name << ": done before\n";
    return true;
  }
  std::vector<std::string> argv = stage.argv;
  // Resumable commands continue what an interrupted invocation left.
  if (argv[0] == "train" && fs::exists(fs::path(argv[6]) / "checkpoint.pt")) {
    argv.push_back("--resume");
  }
  if (argv[0] == "eval" && fs::exists(argv.back()) && fs::file_size(argv.back()) > 0) {
    argv.push_back("--resume");
  }
  std::cerr << "[" << i + 1 << "/" << plan.size() << "] " << stage.name << ": " << quoted(argv)
            << "\n";
  const pid_t pid = spawn_child(argv, stage.stdout_file);
  if (pid < 0) {
    failure = "cannot start stage '" + stage.name + "'";
    return false;
  }
  if (stage.name.rfind("table ", 0) != 0) ran_work = true;
  running[pid] = {i, argv, Clock::now()};
  return true;
}

// Waits for one child and records it; false on a failure or interruption.
bool Reproduction::reap() {
  int status = 0;
  pid_t pid = -1;
  bool forwarded = false;
  struct rusage usage {};
  while ((pid = wait4(-1, &status, 0, &usage)) < 0) {
    if (errno != EINTR) {
      failure = std::string("waitpid: ") + std::strerror(errno);
      return false;
    }
    // A signal sent to this process alone reaches the running commands too.
    if (g_reproduce_stop && !forwarded) {
      for (const auto& [child, r] : running) kill(child, SIGINT);
      forwarded = true;
    }
  }
  auto it = running.find(pid);
  if (it == running.end()) return true;
  const Running r = it->second;
  running.erase(it);
  const Stage& stage = plan[r.stage];
  const int code = finish_child(status, stage.stdout_file);
  auto& record = manifest["stages"][stage.name];
  record["wall_s"] =
      record.value("wall_s", 0.0) + std::chrono::duration<double>(Clock::now() - r.t0).count();
  record["exit"] = code;
  // CPU time of the command and every process it waited for (user + system).
  const double cpu = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                     1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  record["cpu_s"] = record.value("cpu_s", 0.0) + cpu;
  invocation_cpu_s += cpu;
  if (r.argv[0] == "train") {
    const fs::path dir = r.argv[6];
    // best.txt: "SR UPDATE" of the checkpoint kept as best.pt (val split).
    std::istringstream best(read_first_line(dir / "best.txt"));
    double sr = -1;
    long long update = -1;
    best >> sr >> update;
    record["checkpoint"] = (dir / "best.pt").string();
    record["val_sr"] = sr >= 0 ? nlohmann::json(100.0 * sr) : nlohmann::json();
    record["checkpoint_update"] = update >= 0 ? nlohmann::json(update) : nlohmann::json();
  }
  if (!save_manifest()) {
    failure = manifest_file.string() + ": cannot write";
    return false;
  }
  if (code != 0) {
    if (g_reproduce_stop || code == 130) {
      interrupted = true;
      std::cerr << "datnav: '" << stage.name << "' stopped\n";
    } else {
      failure = "stage '" + stage.name + "' failed (exit " + std::to_string(code) +
                "): " + quoted(r.argv);
    }
    return false;
  }
  if (r.argv[0] == "train" && !fs::exists(fs::path(r.argv[6]) / "best.pt")) {
    failure = stage.name + ": training wrote no best.pt (no validation ran)";
    return false;
  }
  if (!stage.done.empty() && !write_atomic(stage.done, quoted(r.argv) + "\n")) {
    failure = stage.done.string() + ": cannot write";
    return false;
  }
  // A finished run goes into the first --results folder at once.
  if (with_results && r.argv[0] == "eval" && stage.chain > 0 &&
      !publish(static_cast<std::size_t>(stage.chain - 1)))
    return false;
  return true;
}

void Reproduction::run_stages() {
  // Stages alone in order; between them, chains side by side (--parallel).
  std::size_t i = 0;
  while (i < plan.size() && !failure && !interrupted && !g_reproduce_stop) {
    if (plan[i].chain < 0) {
      if (plan[i].name == "cache") {
        if (with_results && !resolved && !resolve_committed()) break;
        // Every row x seed done (here or committed): the cache is not needed.
        bool chains = false, all_done = true;
        for (const auto& st : plan) {
          if (st.chain < 0) continue;
          chains = true;
          all_done = all_done && fs::exists(st.done);
        }
        if (chains && all_done && !fs::exists(plan[i].done)) {
          std::cerr << "[" << i + 1 << "/" << plan.size()
                    << "] cache: not needed (every row x seed is done)\n";
          ++i;
          continue;
        }
      }
      bool skipped = false;
      if (!start(i, skipped)) break;
      if (!skipped) reap();
      ++i;
      continue;
    }
    std::size_t end = i;
    std::map<int, std::vector<std::size_t>> chains;  // chain -> its stages, in order
    while (end < plan.size() && plan[end].chain >= 0) {
      chains[plan[end].chain].push_back(end);
      ++end;
    }
    std::map<int, std::size_t> next;  // chain -> position of its next stage
    std::set<int> busy;               // chains with a stage running
    // The longest chains first (imitation + RL, then RL only, then the random
    // agent's test), so that the last ones to run are short and no core
    // idles long at the end; within a kind, the plan's order.
    std::vector<int> order;
    order.reserve(chains.size());
    for (const auto& [chain, stages] : chains) order.push_back(chain);
    auto cost = [&](int chain) {
      int c = 0;
      for (std::size_t k : chains[chain]) {
        const auto& argv = plan[k].argv;
        if (argv[0] != "train") continue;
        const bool imitation =
            std::find(argv.begin(), argv.end(), "--imitation-updates") != argv.end();
        c = std::max(c, imitation ? 2 : 1);
      }
      return c;
    };
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return cost(a) > cost(b); });
    while (!failure && !interrupted && !g_reproduce_stop) {
      // Fill the free slots with the next stage of idle chains.
      for (int chain : order) {
        const auto& stages = chains[chain];
        if (static_cast<int>(running.size()) >= args->parallel) break;
        if (busy.count(chain)) continue;
        while (next[chain] < stages.size()) {
          bool skipped = false;
          if (!start(stages[next[chain]], skipped)) break;
          ++next[chain];
          if (!skipped) {
            busy.insert(chain);
            break;
          }
        }
        if (failure) break;
      }
      if (running.empty()) break;
      if (!reap()) break;
      busy.clear();
      for (const auto& [pid, r] : running) busy.insert(plan[r.stage].chain);
    }
    i = end;
  }
}

int Reproduction::finish() {
  // Whatever stopped the run, the commands still running stop cleanly first.
  if (!running.empty()) {
    for (const auto& [pid, r] : running) kill(pid, SIGINT);
    while (!running.empty()) reap();
  }
  if (failure) return fail(*failure);
  if (interrupted) {
    std::cerr << "datnav: interrupted; rerun the same command to continue\n";
    return 130;
  }
  if (g_reproduce_stop) {
    std::cerr << "datnav: interrupted; rerun the same command to continue\n";
    return 130;
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  // An invocation that only rewrote the tables (every run done before) keeps
  // the figures of the last one that ran work.
  if (ran_work || !manifest.contains("last_invocation_cpu_s")) {
    manifest["last_invocation_wall_s"] = wall_s;
    manifest["last_invocation_cpu_s"] = invocation_cpu_s;
  }
  if (!save_manifest()) return 1;
  // How busy the cores were: this invocation's CPU over its wall time, and
  // the CPU every stage has recorded so far (earlier invocations, shards and
  // committed runs included).
  double recorded_cpu_s = 0;
  for (const auto& [name, record] : manifest["stages"].items())
    recorded_cpu_s += record.value("cpu_s", 0.0);
  char usage_line[256];
  std::snprintf(usage_line, sizeof usage_line,
                "CPU: %.2f core-hours in %.2f h (%.2f cores busy on average, --parallel %d); "
                "%.2f core-hours recorded by every stage so far\n",
                invocation_cpu_s / 3600, wall_s / 3600,
                wall_s > 0 ? invocation_cpu_s / wall_s : 0.0, args->parallel,
                recorded_cpu_s / 3600);
  std::cerr << usage_line;
  if (args->prepare_only) {
    std::cerr << "prepared " << out.string()
              << " (scenes, episodes, cache); now the shards (--shard i/N), then the same "
                 "command again for the tables\n";
    return 0;
  }
  if (!args->shard.empty()) {
    std::cerr << "shard " << args->shard << ": " << plan.size()
              << " stages done; the same command without --shard writes the tables once "
                 "every shard has finished\n";
    return 0;
  }
  std::ifstream table(out / "table.md");
  std::cout << table.rdbuf();
  std::cerr << "tables: " << (out / "table.md").string()
            << ", table.tex, table.csv; manifest: " << manifest_file.string() << "\n";
  return 0;
}

}  // namespace datnav::reproduction

namespace datnav {

int run_reproduction(const ReproduceConfig& config) {
  return reproduction::Reproduction(config).run();
}

}  // namespace datnav
