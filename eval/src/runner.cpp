#include "datnav/eval/runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "datnav/agent/agent.h"
#include "datnav/agent/shortest_path_planner.h"
#include "datnav/base/categories.h"
#include "datnav/base/file_io.h"
#include "datnav/base/hash.h"
#include "datnav/base/json_checked.h"
#include "datnav/base/worker_pool.h"
#include "datnav/env/cached_environment.h"
#include "datnav/env/task.h"
#include "datnav/eval/offline.h"
#include "datnav/render/egl_context.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct Output {
  std::mutex mutex;
  AppendFile file;
  int finished = 0, successes = 0;
  long steps = 0;
  // Appends one record; a failed write (disk full) leaves the file ending
  // after the last complete record.
  Expected<bool> write(const EpisodeRecord& r) {
    const std::string line = record_to_json_line(r) + "\n";
    std::lock_guard<std::mutex> lock(mutex);
    auto written = file.append(line);  // one write(2): a crash loses at most the episodes in flight
    if (!written) return written;
    ++finished;
    successes += r.success;
    steps += r.length;
    return true;
  }
};

// What a record says about the run that made it, for messages.
std::string describe_run(const EpisodeRecord& r) {
  return "agent " + r.agent + ", seed " + std::to_string(r.seed) +
         (r.run.empty() ? "" : ", run " + r.run);
}

// Reads the records already in `file`. Only an unterminated last line is a
// torn write (a crash or a full disk): it is cut off. Every other bad line,
// and records of another run, are errors; a file that cannot be read is never
// touched.
Expected<std::set<std::string>> completed_episodes(
    const std::string& file, const EpisodeRecord& expected,
    const std::function<void(const std::string&)>& warning) {
  std::set<std::string> done;
  std::error_code ec;
  if (!fs::exists(file, ec)) return done;
  if (!fs::is_regular_file(file, ec)) return make_error(file, "is not a regular file");
  std::ifstream in(file, std::ios::binary);
  if (!in) return make_error(file, "cannot be read: " + describe_errno(errno));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return make_error(file, "cannot be read: " + describe_errno(errno));
  in.close();
  std::size_t begin = 0;
  int number = 0;
  while (begin < text.size()) {
    const std::size_t newline = text.find('\n', begin);
    ++number;
    const std::string where = file + ":" + std::to_string(number);
    if (newline == std::string::npos) {  // torn last line: drop it
      fs::resize_file(file, begin, ec);
      if (ec) return make_error(file, "cannot cut off the torn last line: " + ec.message());
      if (warning)
        warning(where + ": dropped an incomplete last line (" +
                std::to_string(text.size() - begin) + " bytes)");
      break;
    }
    const std::string line = text.substr(begin, newline - begin);
    begin = newline + 1;
    if (line.empty()) continue;
    auto record = record_from_json_line(line, where);
    if (!record) return record.error();
    const bool same = record->run.empty()
                          ? record->agent == expected.agent && record->seed == expected.seed
                          : record->run == expected.run;
    if (!same)
      return make_error(where, "was written by another run (" + describe_run(*record) +
                                   ") than this one (" + describe_run(expected) +
                                   "): --resume only continues the same agent, seed, episode "
                                   "file and settings; choose another --out");
    done.insert(record->episode_id);
  }
  return done;
}

std::uint64_t fnv1a(std::string_view text) { return fnv1a64(text, kKeyHashBasis); }

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--";
  const int s = static_cast<int>(std::lround(seconds));
  char buffer[32];
  if (s >= 3600) {
    std::snprintf(buffer, sizeof buffer, "%dh%02dm", s / 3600, (s / 60) % 60);
  } else {
    std::snprintf(buffer, sizeof buffer, "%dm%02ds", s / 60, s % 60);
  }
  return buffer;
}

}  // namespace

std::uint64_t episode_frame_key(std::uint64_t seed, const std::string& episode_id) {
  return keyed_random(seed, episode_id, 0x5eed);
}

std::string record_to_json_line(const EpisodeRecord& r) {
  json j = {{"episode_id", r.episode_id},
            {"scene_id", r.scene_id},
            {"room_type", r.room_type},
            {"object_category", r.object_category},
            {"agent", r.agent},
            {"seed", r.seed},
            {"success", r.success},
            {"L", r.length},
            {"L_star", r.optimal},
            {"seen_step_gt", r.seen_step_gt},
            {"seen_step_detector", r.seen_step_detector},
            {"lost_step_detector", r.lost_step_detector},
            {"collisions", r.collisions},
            {"called_done", r.called_done},
            {"actions", r.actions},
            {"poses", r.poses}};
  if (!r.run.empty()) j["run"] = r.run;
  return j.dump();
}

Expected<EpisodeRecord> record_from_json_line(const std::string& line, const std::string& where) {
  auto parsed = parse_json_checked(line, where);
  if (!parsed) return parsed.error();
  const json& j = *parsed;
  if (!j.is_object()) return make_error(where, "malformed result line: not a JSON object");
  try {
    EpisodeRecord r;
    r.episode_id = j.at("episode_id").get<std::string>();
    r.scene_id = j.value("scene_id", "");
    r.room_type = j.value("room_type", "");
    r.object_category = j.value("object_category", "");
    r.agent = j.value("agent", "");
    r.run = j.value("run", "");
    if (j.contains("seed")) {
      auto seed = json_uint64(j["seed"], where, "seed");
      if (!seed) return seed.error();
      r.seed = *seed;
    }
    r.success = j.at("success").get<bool>();
    // (field, destination, value when absent); std::nullopt: the field is required.
    constexpr std::optional<int> required;
    for (auto [name, out, fallback] :
         {std::tuple{"L", &r.length, required}, std::tuple{"L_star", &r.optimal, required},
          std::tuple{"seen_step_gt", &r.seen_step_gt, std::optional<int>(-1)},
          std::tuple{"seen_step_detector", &r.seen_step_detector, std::optional<int>(-1)},
          std::tuple{"lost_step_detector", &r.lost_step_detector, std::optional<int>(-2)},
          std::tuple{"collisions", &r.collisions, std::optional<int>(0)}}) {
      if (!j.contains(name)) {
        if (!fallback) return make_error(where, std::string("missing field \"") + name + "\"");
        *out = *fallback;
        continue;
      }
      auto v = json_int(j[name], where, name);
      if (!v) return v.error();
      *out = *v;
    }
    if (r.lost_step_detector >= 0 &&
        (r.seen_step_detector < 0 || r.lost_step_detector <= r.seen_step_detector)) {
      return make_error(where, "lost_step_detector must come after seen_step_detector");
    }
    r.called_done = j.value("called_done", false);
    r.actions = j.value("actions", std::vector<std::string>{});
    r.poses = j.value("poses", std::vector<std::string>{});
    if (r.length < 0 || r.optimal < 1) return make_error(where, "L must be >= 0 and L_star >= 1");
    if (!r.actions.empty() && static_cast<int>(r.actions.size()) != r.length) {
      return make_error(where, "L does not match the number of actions");
    }
    return r;
  } catch (const json::exception& e) {
    return make_error(where, std::string("malformed result line: ") + e.what());
  }
}

std::string run_id(const RunConfig& c, const std::string& episodes_text) {
  const ProtocolConfig& p = c.protocol;
  char episodes[17];
  std::snprintf(episodes, sizeof episodes, "%016llx",
                static_cast<unsigned long long>(fnv1a(episodes_text)));
  const json identity = {
      {"format", "datnav-run/1"},
      {"agent", c.agent},
      {"seed", c.seed},
      {"episodes", episodes},
      {"max_steps", c.max_steps},
      {"detector", detector_spec_of(c.environment).text()},
      {"actions", c.sample ? "sample" : "argmax"},
      {"render", c.render},
      {"size", {c.environment.render_config.width, c.environment.render_config.height}},
      {"protocol",
       {p.grid_size, p.rotate_step_deg, p.look_step_deg, p.horizon_min_deg, p.horizon_max_deg,
        p.max_floor_slope_deg, p.vertical_fov_deg, p.aspect, p.visibility_distance, p.body.radius,
        p.body.height, p.body.step_height, p.body.camera_height}}};
  char id[17];
  std::snprintf(id, sizeof id, "%016llx", static_cast<unsigned long long>(fnv1a(identity.dump())));
  return id;
}

Expected<std::pair<int, int>> parse_shard(const std::string& text) {
  int i = -1, n = -1;
  char tail;
  if (std::sscanf(text.c_str(), "%d/%d%c", &i, &n, &tail) != 2 || n < 1 || i < 0 || i >= n) {
    return make_error("--shard \"" + text + "\"", "expected i/N with 0 <= i < N");
  }
  return std::make_pair(i, n);
}

void print_run_warning(const std::string& message) {
  std::fprintf(stderr, "datnav: %s\n", message.c_str());
}

void draw_run_progress(const RunProgress& p) {
  if (p.total == 0) return;
  const double rate = p.seconds > 0 ? p.finished / p.seconds : 0;
  const int width = 30;
  const int filled = static_cast<int>(width * double(p.finished) / p.total);
  std::fprintf(stderr, "\r[%s%s] %d/%zu episodes  %.1f ep/s  ETA %s  SR %.1f%%   ",
               std::string(filled, '=').c_str(), std::string(width - filled, ' ').c_str(),
               p.finished, p.total, rate,
               format_duration(rate > 0 ? (p.total - p.finished) / rate : NAN).c_str(),
               p.finished ? 100.0 * p.successes / p.finished : 0.0);
  if (p.last) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

namespace {

// A run of episodes of one scene in the work list, claimed by one worker.
struct SceneBlock {
  std::size_t begin = 0, end = 0;  // in the work list
  long budget = 0;                 // sum of the episodes' step limits
};

int step_limit(const RunConfig& config, const Episode& e) {
  return config.max_steps > 0 ? config.max_steps : evaluation_step_limit(e.room_type);
}

// The size of the images the run renders (the agent's where
// follow_agent_image_size is set); refused where the agent was trained on
// another detector or image size. May replace the run's detector by the
// agent's (follow_agent_detector).
Expected<int> check_agent(RunConfig& config, const Agent& agent) {
  if (const std::string trained = agent.detector(); !trained.empty() && config.render) {
    if (config.follow_agent_detector) {
      auto spec = parse_detector_spec(trained);
      if (!spec) return make_error(config.agent, "records a bad detector: " + spec.error().message);
      apply_detector_spec(*spec, config.environment);
    } else {
      auto same = check_same_detector(config.agent, trained, detector_spec_of(config.environment));
      if (!same) return same.error();
    }
  }
  int image_side = config.environment.render_config.width;
  if (const int trained = agent.image_size(); config.render && trained > 0) {
    if (config.follow_agent_image_size) {
      image_side = trained;
    } else if (trained != config.environment.render_config.width ||
               trained != config.environment.render_config.height) {
      return make_error(config.agent, "was trained on " + std::to_string(trained) + " x " +
                                          std::to_string(trained) + " images but the run renders " +
                                          std::to_string(config.environment.render_config.width) +
                                          " x " +
                                          std::to_string(config.environment.render_config.height) +
                                          " (pass --size " + std::to_string(trained) + ")");
    }
  }
  return image_side;
}

// The run's episodes, checked against the agent's target set and against the
// scenes or the cache; scene_path gets each scene's folder or cache folder.
Expected<std::vector<Episode>> read_run_episodes(const RunConfig& config, const Agent& agent,
                                                 std::map<std::string, std::string>& scene_path) {
  auto episodes = read_episodes(config.episodes_file);
  if (!episodes) return episodes.error();
  // An agent trained on one target set cannot take another's rows: refuse the
  // run before any episode (each scene's own set is checked again when built).
  if (const std::string trained = agent.target_set(); !trained.empty()) {
    for (const Episode& e : *episodes) {
      const TargetSet& set = target_set_of_room_type(e.room_type);
      if (set.name != trained)
        return make_error(config.agent, "was trained on the " + trained +
                                            " target set but episode " + e.episode_id + " (" +
                                            e.room_type + ", " + e.scene_id + ") uses " +
                                            std::string(set.name) + " (" +
                                            std::to_string(set.size()) + " categories)");
    }
  }
  if (!config.cache_dir.empty()) {
    auto cache = discover_cache(config.cache_dir);
    if (!cache) return cache.error();
    auto valid = validate_against_cache(*episodes, *cache, config.protocol, config.episodes_file);
    if (!valid) return valid.error();
    for (const auto& c : *cache) scene_path[c.scene_id] = c.dir;
  } else {
    auto scenes = discover_scenes(config.scenes_dir);
    if (!scenes) return scenes.error();
    auto valid = validate_against(*episodes, *scenes, config.protocol, config.episodes_file);
    if (!valid) return valid.error();
    for (const auto& s : *scenes) scene_path[s.scene_id] = s.path;
  }
  return episodes;
}

// The schedule: `work` in scene-major order, cut into one block of episodes
// per scene. A worker claims a whole block, so that each scene is built once
// per run whatever the number of workers, and no two workers hold the same
// scene. Records do not depend on which worker runs an episode (the agent and
// the detector are keyed by (seed, episode)), so any assignment gives the same
// records.
std::vector<SceneBlock> schedule_blocks(const RunConfig& config,
                                        std::vector<const Episode*>& work) {
  std::stable_sort(work.begin(), work.end(),
                   [](const Episode* a, const Episode* b) { return a->scene_id < b->scene_id; });
  std::vector<SceneBlock> blocks;
  for (std::size_t i = 0; i < work.size(); ++i) {
    if (blocks.empty() || work[i]->scene_id != work[blocks.back().begin]->scene_id)
      blocks.push_back({i, i, 0});
    blocks.back().end = i + 1;
    blocks.back().budget += step_limit(config, *work[i]);
  }
  // Fewer scenes than workers: split the largest block in two until every
  // worker has one (such a scene is then built once per block holding it), so
  // that one scene and 8 workers still keeps 8 workers busy.
  while (blocks.size() < static_cast<std::size_t>(std::max(config.workers, 1))) {
    const auto largest = std::max_element(
        blocks.begin(), blocks.end(),
        [](const SceneBlock& a, const SceneBlock& b) { return a.end - a.begin < b.end - b.begin; });
    if (largest == blocks.end() || largest->end - largest->begin < 2) break;
    const std::size_t middle = largest->begin + (largest->end - largest->begin) / 2;
    SceneBlock second{middle, largest->end, 0};
    largest->end = middle;
    largest->budget = 0;
    for (std::size_t i = largest->begin; i < largest->end; ++i)
      largest->budget += step_limit(config, *work[i]);
    for (std::size_t i = second.begin; i < second.end; ++i)
      second.budget += step_limit(config, *work[i]);
    blocks.insert(largest + 1, second);
  }
  // With several workers, longest blocks first (ties in scene order), so that
  // the last block to start is a short one and the workers finish close
  // together; one worker keeps scene order (the file order of earlier runs).
  if (config.workers > 1) {
    std::stable_sort(blocks.begin(), blocks.end(),
                     [](const SceneBlock& a, const SceneBlock& b) { return a.budget > b.budget; });
  }
  return blocks;
}

// The workers of one run: each claims blocks of the schedule, builds their
// scene, runs their episodes and appends the records; the first error stops
// them all.
class Workers {
 public:
  Workers(const RunConfig& config, const std::atomic<bool>* stop, const AgentOptions& options,
          int image_side, const std::map<std::string, std::string>& scene_path,
          const std::vector<const Episode*>& work, const std::vector<SceneBlock>& blocks,
          const std::string& run, Output& output)
      : config_(config),
        stop_(stop),
        agent_options_(options),
        image_side_(image_side),
        scene_path_(scene_path),
        work_(work),
        blocks_(blocks),
        run_(run),
        output_(output),
        next_block_(blocks.size()),
        worlds_(world_options(config)) {}

  // Runs the workers (config.workers threads) to the end, reporting progress
  // through config.progress; fills `summary`'s counts and times.
  void run(RunSummary& summary);
  std::optional<Error>& failure() { return failure_; }

 private:
  void work();
  void fail(Error e) {
    std::lock_guard<std::mutex> lock(error_mutex_);
    failure_ = std::move(e);
    failed_ = true;
  }
  void report(std::size_t todo);
  static WorldOptions world_options(const RunConfig& config) {
    WorldOptions options;
    options.protocol = config.protocol;
    return options;
  }

  const RunConfig& config_;
  const std::atomic<bool>* stop_;
  const AgentOptions agent_options_;
  const int image_side_;
  const std::map<std::string, std::string>& scene_path_;
  const std::vector<const Episode*>& work_;
  const std::vector<SceneBlock>& blocks_;
  const std::string& run_;
  Output& output_;
  WorkQueue next_block_;
  // Workers whose blocks are of one scene (a scene split between workers)
  // share its World.
  WorldShare worlds_;
  std::atomic<int> scenes_built_{0};
  std::mutex error_mutex_;
  std::optional<Error> failure_;
  std::atomic<bool> failed_{false};
  Clock::time_point start_time_ = Clock::now();
};

void Workers::work() {
  const bool cached = !config_.cache_dir.empty();
  auto agent_or = make_agent(config_.agent, agent_options_);
  std::unique_ptr<Agent> agent = std::move(agent_or).value();
  std::string loaded_scene;
  std::unique_ptr<EnvironmentInterface> env;
  std::map<std::string, std::vector<int>> distances;  // per category of the loaded scene
  EnvironmentConfig env_config = config_.environment;
  env_config.render = config_.render;
  env_config.render_config.set_image_size(image_side_);
  env_config.detector.seed = config_.seed;
  // A cache with the agent's encoder features serves them instead of images.
  if (cached) env_config.cached_features_spec = agent->image_features_spec();
  SceneBlock block;
  std::size_t index = 0;
  while (true) {
    if ((stop_ && stop_->load()) || failed_.load()) return;
    if (index == block.end) {  // claim the next scene
      const auto b = next_block_.next();
      if (!b) return;
      block = blocks_[*b];
      index = block.begin;
    }
    const Episode& e = *work_[index++];
    if (e.scene_id != loaded_scene) {
      env.reset();
      distances.clear();
      const std::string& path = scene_path_.at(e.scene_id);
      auto created = [&]() -> Expected<std::unique_ptr<EnvironmentInterface>> {
        if (cached) return open_cached_environment(path, env_config);
        auto world = worlds_.open(path);
        if (!world) return world.error();
        return open_live_environment(std::move(world).value(), env_config);
      }();
      if (!created) return fail(created.error());
      env = std::move(created).value();
      loaded_scene = e.scene_id;
      ++scenes_built_;
    }
    const TargetSet& targets = env->target_set();
    const auto target = targets.index(e.object_category);
    const std::string trained = agent->target_set();
    if (!target || (!trained.empty() && trained != targets.name)) {
      return fail(make_error(
          config_.episodes_file,
          "episode " + e.episode_id + ": " +
              (!target ? "target " + e.object_category + " is not in scene " + e.scene_id +
                             "'s target set " + std::string(targets.name)
                       : "scene " + e.scene_id + " uses the " + std::string(targets.name) +
                             " target set but " + config_.agent + " was trained on " + trained)));
    }
    auto& distance = distances[e.object_category];
    if (distance.empty()) distance = distances_to_goal(*env, env->goal_states(e.object_category));
    ShortestPathPlanner planner(*env, distance);
    if (agent->privileged()) agent->attach(&planner);
    EpisodeSpec spec;
    spec.episode_id = e.episode_id;
    spec.scene_id = e.scene_id;
    spec.room_type = e.room_type;
    spec.target = *target;
    spec.target_name = e.object_category;
    spec.target_set = std::string(targets.name);
    spec.seed = config_.seed;
    EpisodeSettings settings;
    settings.seed = config_.seed;
    settings.limit = step_limit(config_, e);
    settings.protocol = config_.protocol;
    settings.run = run_;
    auto r = run_episode(*env, agent.get(), e, spec, settings);
    if (!r) return fail(r.error());
    if (auto written = output_.write(*r); !written) {
      std::lock_guard<std::mutex> lock(error_mutex_);
      if (!failure_)
        failure_ = Error{written.error().message +
                         "; every complete record is kept: free some space and rerun with "
                         "--resume"};
      failed_ = true;
      return;
    }
  }
}

// Progress to the caller while the workers run: done, time, successes.
void Workers::report(std::size_t todo) {
  const bool stopping = (stop_ && stop_->load()) || [&] {
    std::lock_guard<std::mutex> lock(error_mutex_);
    return failure_.has_value();
  }();
  if (!config_.progress || stopping) return;
  int finished, successes;
  {
    std::lock_guard<std::mutex> lock(output_.mutex);
    if (static_cast<std::size_t>(output_.finished) >= todo) return;
    finished = output_.finished;
    successes = output_.successes;
  }
  config_.progress({finished, todo, successes,
                    std::chrono::duration<double>(Clock::now() - start_time_).count(), false});
}

void Workers::run(RunSummary& summary) {
  start_time_ = Clock::now();
  // llvmpipe sized for the workers that render at once, before the first
  // renderer (LP_NUM_THREADS, unless the user set it).
  if (config_.render && config_.cache_dir.empty())
    size_software_rasteriser(std::min<int>(config_.workers, blocks_.size()));
  std::vector<double> worker_cpu(config_.workers, 0.0);
  const std::size_t todo = work_.size();
  run_workers(
      config_.workers,
      [&](int w) {
        work();
        timespec cpu{};
        if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cpu) == 0)
          worker_cpu[w] = static_cast<double>(cpu.tv_sec) + 1e-9 * static_cast<double>(cpu.tv_nsec);
      },
      [&] { report(todo); }, std::chrono::milliseconds(200));
  if (config_.progress) {
    config_.progress({output_.finished, todo, output_.successes,
                      std::chrono::duration<double>(Clock::now() - start_time_).count(), true});
  }
  if (auto closed = output_.file.close(); !closed && !failure_) failure_ = closed.error();
  summary.finished = output_.finished;
  summary.successes = output_.successes;
  summary.steps = output_.steps;
  summary.scenes_built = scenes_built_.load();
  summary.worker_cpu_seconds = std::move(worker_cpu);
  summary.seconds = std::chrono::duration<double>(Clock::now() - start_time_).count();
}

}  // namespace

Expected<EpisodeRecord> run_episode(EnvironmentInterface& env, Agent* agent, const Episode& e,
                                    const EpisodeSpec& spec, const EpisodeSettings& settings,
                                    const EpisodeHooks& hooks) {
  if (!agent && !hooks.action)
    return make_error(e.episode_id, "run_episode needs an agent or an action source");
  if (agent) agent->reset(spec);
  const Observation* obs =
      &env.reset(e.start, spec.target, episode_frame_key(settings.seed, e.episode_id));
  EpisodeRecord r;
  r.episode_id = e.episode_id;
  r.scene_id = e.scene_id;
  r.room_type = e.room_type;
  r.object_category = e.object_category;
  if (agent) r.agent = agent->name();
  r.seed = settings.seed;
  r.run = settings.run;
  r.optimal = e.optimal_actions;
  r.poses.push_back(state_key(env.pose(), settings.protocol));
  if (env.truth().target_visible) r.seen_step_gt = 0;
  if (env.truth().detector_sees) r.seen_step_detector = 0;
  if (hooks.observe) {
    if (auto ok = hooks.observe(EpisodeStep{0, nullptr, obs, &r}); !ok) return ok.error();
  }
  const int limit = settings.limit;
  r.actions.reserve(limit);
  r.poses.reserve(limit + 1);
  for (int step = 0; step < limit; ++step) {
    const Action a = hooks.action ? hooks.action(step) : agent->act(*obs);
    obs = &env.step(a);
    const StepTruth& truth = env.truth();
    r.actions.emplace_back(action_name(a));
    r.poses.push_back(state_key(env.pose(), settings.protocol));
    r.collisions += truth.collided;
    if (r.seen_step_gt < 0 && truth.target_visible) r.seen_step_gt = step + 1;
    if (r.seen_step_detector < 0) {
      if (truth.detector_sees) r.seen_step_detector = step + 1;
    } else if (r.lost_step_detector < 0 && !truth.detector_sees) {
      r.lost_step_detector = step + 1;
    }
    if (truth.done) {
      r.called_done = true;
      r.success = step_succeeded(truth);
    }
    r.length = static_cast<int>(r.actions.size());
    if (hooks.observe) {
      if (auto ok = hooks.observe(EpisodeStep{step + 1, &a, obs, &r}); !ok) return ok.error();
    }
    if (truth.done) break;
  }
  r.length = static_cast<int>(r.actions.size());
  return r;
}

Expected<RunSummary> run_evaluation(const RunConfig& given, const std::atomic<bool>* stop) {
  RunConfig config = given;  // the agent's detector may replace the run's (follow_agent_detector)
  if (config.workers < 1 || config.workers > 256)
    return make_error("--workers", "must be in 1..256");
  if (config.max_steps < 0) return make_error("--max-steps", "must be positive");
  const AgentOptions agent_options{.sample = config.sample};
  auto agent_check = make_agent(config.agent, agent_options);
  if (!agent_check) return agent_check.error();
  auto image_side = check_agent(config, **agent_check);
  if (!image_side) return image_side.error();
  std::map<std::string, std::string> scene_path;  // scene id -> scene folder or cache folder
  auto episodes = read_run_episodes(config, **agent_check, scene_path);
  if (!episodes) return episodes.error();

  RunSummary summary;
  std::vector<const Episode*> work;
  for (std::size_t i = 0; i < episodes->size(); ++i) {
    if (static_cast<int>(i % config.shard_count) == config.shard_index)
      work.push_back(&(*episodes)[i]);
  }
  summary.total = static_cast<int>(work.size());
  std::error_code ec;
  if (fs::is_directory(config.out, ec))
    return make_error(config.out, "is a folder; --out names the results file (.jsonl)");
  if (!config.resume && fs::exists(config.out, ec) && fs::file_size(config.out, ec) > 0) {
    return make_error(
        config.out, "already holds results; pass --resume to continue it or choose another --out");
  }
  auto episodes_text = read_maybe_gzip(config.episodes_file);
  if (!episodes_text) return episodes_text.error();
  EpisodeRecord identity;  // what every record of this run says about it
  identity.agent = (*agent_check)->name();
  identity.seed = config.seed;
  identity.run = run_id(config, *episodes_text);

  Output output;
  if (const auto parent = fs::path(config.out).parent_path(); !parent.empty()) {
    fs::create_directories(parent, ec);
    if (ec) return make_error(parent.string(), "cannot be created: " + ec.message());
  }
  // Locked before it is read, so that two processes on one --out cannot both resume it.
  auto opened = AppendFile::open(config.out);
  if (!opened) return opened.error();
  output.file = std::move(opened).value();
  if (config.resume) {
    auto done = completed_episodes(config.out, identity, config.warning);
    if (!done) return done.error();
    const std::size_t before = work.size();
    work.erase(std::remove_if(work.begin(), work.end(),
                              [&](const Episode* e) { return done->count(e->episode_id) > 0; }),
               work.end());
    summary.skipped = static_cast<int>(before - work.size());
  }
  const std::vector<SceneBlock> blocks = schedule_blocks(config, work);
  Workers workers(config, stop, agent_options, *image_side, scene_path, work, blocks, identity.run,
                  output);
  workers.run(summary);
  summary.interrupted = stop && stop->load() && summary.finished + summary.skipped < summary.total;
  if (workers.failure()) return *workers.failure();
  return summary;
}

}  // namespace datnav
