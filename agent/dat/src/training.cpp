#include "datnav/dat/training.h"
#include "datnav/dat/learned_detector.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include "datnav/agent/agent.h"
#include "datnav/base/categories.h"
#include "datnav/base/file_io.h"
#include "datnav/dat/dat_agent.h"
#include "datnav/dat/image_encoder.h"
#include "datnav/dat/torch_info.h"
#include "datnav/env/planning.h"
#include "datnav/env/task.h"

namespace datnav::dat {
namespace {

namespace fs = std::filesystem;

// A uniform number in [0, 1) keyed by (seed, what, counter).
double uniform(std::uint64_t seed, const std::string& what, std::uint64_t counter) {
  return static_cast<double>(keyed_random(seed, what, counter) >> 11) * 0x1.0p-53;
}
std::size_t pick(std::uint64_t seed, const std::string& what, std::uint64_t counter,
                 std::size_t n) {
  return std::min(n - 1,
                  static_cast<std::size_t>(uniform(seed, what, counter) * static_cast<double>(n)));
}

// A scene's targets and their distance fields: the same for every slot that
// draws the scene, so a run computes them once per scene (SceneGoalsByName).
struct SceneGoals {
  std::vector<int> targets;                // category indices with a reachable goal
  std::vector<std::vector<int>> distance;  // per entry of `targets`
  std::vector<std::vector<int>> goals;     // per entry of `targets`: states at distance 0
};
using SceneGoalsByName = std::map<std::string, std::shared_ptr<const SceneGoals>, std::less<>>;

// One environment slot of the batch: its scene and that scene's goals.
struct Slot {
  std::string scene;
  std::unique_ptr<EnvironmentInterface> env;
  std::shared_ptr<const SceneGoals> scene_goals;
  const std::vector<int>& targets() const { return scene_goals->targets; }
  const std::vector<int>& distance(int target) const {
    return scene_goals->distance[static_cast<std::size_t>(target)];
  }
  const std::vector<int>& goals(int target) const {
    return scene_goals->goals[static_cast<std::size_t>(target)];
  }
  std::unique_ptr<InputBuilder> inputs;
  // The running episode.
  int target = 0;  // index into `targets`
  int steps = 0;
  float episode_return = 0;
  const Observation* observation = nullptr;
  std::uint64_t episodes = 0;  // started in this update (keys the next start)
};

// The targets of the scene's room type (a single room's, or an apartment's
// whole set; a scene without a room type: every category of its set) that
// some state sees, with their distance fields.
Expected<std::shared_ptr<const SceneGoals>> scene_goals_of(EnvironmentInterface& env,
                                                           const std::string& scene) {
  const TargetSet& set = env.target_set();
  std::vector<std::string_view> names;
  for (auto name : targets_of_room_type(env.room_type())) {
    if (set.contains(name)) names.push_back(name);
  }
  if (names.empty()) names.assign(set.categories.begin(), set.categories.end());
  auto out = std::make_shared<SceneGoals>();
  for (auto name : names) {
    const auto& goal = env.goal_states(std::string(name));
    if (std::find(goal.begin(), goal.end(), std::uint8_t{1}) == goal.end()) continue;
    out->targets.push_back(*set.index(name));
    out->distance.push_back(distances_to_goal(env, goal));
    auto& goals = out->goals.emplace_back();
    for (std::size_t s = 0; s < goal.size(); ++s) {
      if (goal[s]) goals.push_back(static_cast<int>(s));
    }
  }
  if (out->targets.empty()) {
    return make_error(scene, "no target category is visible from any reachable state");
  }
  return std::shared_ptr<const SceneGoals>(std::move(out));
}

Expected<bool> load_scene(Slot& slot, const std::string& scene, const EnvironmentOpener& open,
                          const DatConfig& config, SceneGoalsByName& known) {
  if (slot.scene == scene && slot.env) return true;
  slot.env.reset();
  auto env = open(scene);
  if (!env) return env.error();
  const TargetSet& set = (*env)->target_set();
  if (set.name != config.target_set)
    return make_error(scene, "uses the " + std::string(set.name) + " target set (" +
                                 std::to_string(set.size()) + " categories) but the model's is " +
                                 config.target_set +
                                 " (set target_set in the model config, or "
                                 "train on scenes of one set)");
  slot.env = std::move(env).value();
  slot.scene = scene;
  auto found = known.find(scene);
  if (found == known.end()) {
    auto goals = scene_goals_of(*slot.env, scene);
    if (!goals) return goals.error();
    found = known.emplace(scene, std::move(goals).value()).first;
  }
  slot.scene_goals = found->second;
  return true;
}

// A start state towards `target` (index into slot.targets()) at distance >= min_distance.
int draw_state(const Slot& slot, int target, int min_distance, std::uint64_t seed,
               const std::string& what, std::uint64_t counter) {
  const auto& d = slot.distance(target);
  const auto n = d.size();
  for (std::uint64_t attempt = 0; attempt < 64; ++attempt) {
    const auto s = pick(seed, what, counter * 64 + attempt, n);
    if (d[s] >= min_distance) return static_cast<int>(s);
  }
  // Rare (a goal covering nearly all states): the first admissible state after a random one.
  const auto first = pick(seed, what + "/scan", counter, n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto s = (first + i) % n;
    if (d[s] >= min_distance) return static_cast<int>(s);
  }
  return -1;
}

// A goal state of `target` (distance 0), uniform over the goal set.
int draw_goal_state(const Slot& slot, int target, std::uint64_t seed, const std::string& what) {
  const auto& goals = slot.goals(target);
  return goals[pick(seed, what + "/goal", 0, goals.size())];
}

std::string key_of(std::int64_t update, int slot) {
  return std::to_string(update) + "/" + std::to_string(slot);
}

// Text of the fields that fix a run's trajectory (checked on resume).
std::string trajectory_fields(const TrainConfig& c, const std::vector<std::string>& scenes) {
  std::ostringstream o;
  o << "preset=" << c.preset << "\nvariant=" << c.variant << "\nimage_encoder=" << c.image_encoder
    << "\nseed=" << c.seed << "\nenvs=" << c.envs << "\nrollout_steps=" << c.rollout_steps
    << "\nepisode_steps=" << c.episode_steps << "\nscene_switch_updates=" << c.scene_switch_updates
    << "\nimitation_updates=" << c.imitation_updates << "\nwarm_start=" << c.warm_start
    << "\nimitation_batch=" << c.imitation_batch
    << "\nimitation_goal_share=" << c.imitation_goal_share
    << "\nimitation_learning_rate=" << c.imitation_learning_rate
    << "\nreward_success=" << c.reward.success << "\nreward_step=" << c.reward.step
    << "\nreward_move=" << c.reward.move << "\nlearning_rate=" << c.optimiser.learning_rate
    << "\ngamma=" << c.optimiser.gamma << "\ngae_lambda=" << c.optimiser.gae_lambda
    << "\nentropy_weight=" << c.optimiser.entropy_weight
    << "\nvalue_weight=" << c.optimiser.value_weight
    << "\nmax_grad_norm=" << c.optimiser.max_grad_norm << "\nalgorithm=" << c.algorithm
    << "\nppo_epochs=" << c.optimiser.ppo.epochs
    << "\nppo_minibatches=" << c.optimiser.ppo.minibatches << "\nppo_clip=" << c.optimiser.ppo.clip
    << "\nppo_normalise_advantages=" << c.optimiser.ppo.normalise_advantages
    << "\nfeatures=" << c.environment.cached_features_spec
    << "\nimage_size=" << c.environment.render_config.width << "x"
    << c.environment.render_config.height << "\ndetector_seed=" << c.environment.detector.seed
    << "\nscenes=" << scenes.size() << "\n";
  for (const auto& s : scenes) o << "scene=" << fs::path(s).filename().string() << "\n";
  return o.str();
}

const char* kLogHeader =
    "update,phase,loss,policy_loss,value_loss,entropy,imitation_accuracy,episodes,"
    "episode_return,episode_success,validation_sr,env_steps,steps_per_second,elapsed_s\n";

std::string log_row(const TrainProgress& p) {
  char buffer[512];
  std::snprintf(
      buffer, sizeof buffer, "%lld,%s,%.6f,%.6f,%.6f,%.6f,%.4f,%d,%.4f,%.4f,%.4f,%lld,%.1f,%.1f\n",
      static_cast<long long>(p.update), p.phase.c_str(), p.loss, p.policy_loss, p.value_loss,
      p.entropy, p.imitation_accuracy, p.episodes, p.episode_reward, p.episode_success,
      p.validation_sr, static_cast<long long>(p.env_steps), p.steps_per_second, p.elapsed_s);
  return buffer;
}

// Writes `text` to `file` atomically, every step checked (sim/file_io.h).
Expected<bool> write_text(const fs::path& file, const std::string& text) {
  return write_file_atomic(file.string(), text);
}

// Keeps the header and the rows of updates <= `updates` (a resumed run
// rewrites what came after its checkpoint).
Expected<bool> truncate_log(const fs::path& file, std::int64_t updates) {
  std::ifstream in(file);
  if (!in) return make_error(file.string(), "cannot read the training log");
  std::string line, kept;
  std::getline(in, line);
  if (line + "\n" != kLogHeader) return make_error(file.string(), "not a datnav training log");
  kept = line + "\n";
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const auto comma = line.find(',');
    long long u = -1;
    try {
      u = std::stoll(line.substr(0, comma));
    } catch (const std::exception&) {
      break;  // a torn last line
    }
    if (u > updates) break;
    kept += line + "\n";
  }
  return write_text(file, kept);
}

Expected<std::string> read_text(const fs::path& file) {
  std::ifstream in(file);
  if (!in) return make_error(file.string(), "cannot read");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

int expert_action(const EnvironmentInterface& env, const std::vector<int>& distance, int state) {
  const auto a = shortest_path_action(env, distance, state);
  return a ? static_cast<int>(*a) : -1;
}

std::string train_config_to_text(const TrainConfig& config) {
  // The keys of run_schedule_keys() (config.h), in its order.
  const std::vector<std::string>& keys = run_schedule_keys();
  std::ostringstream o;
  o << keys[0] << "=" << config.actor_critic_updates << "\n"
    << keys[1] << "=" << config.checkpoint_every << "\n"
    << keys[2] << "=" << config.validate_every << "\n"
    << keys[3] << "=" << config.log_every << "\n";
  return o.str();
}

namespace {

using Clock = std::chrono::steady_clock;

// The flags train() refuses before it touches anything.
Expected<bool> check_train_config(const TrainConfig& config, std::size_t scenes) {
  if (scenes == 0) return make_error("--scenes", "no training scenes");
  if (config.envs < 1) return make_error("--envs", "must be at least 1");
  if (config.rollout_steps < 1) return make_error("--rollout", "must be at least 1");
  if (config.episode_steps < 1) return make_error("--episode-steps", "must be at least 1");
  if (config.imitation_batch < 1) return make_error("--imitation-batch", "must be at least 1");
  if (config.scene_switch_updates < 1) return make_error("--scene-switch", "must be at least 1");
  if (config.checkpoint_every < 1) return make_error("--checkpoint-every", "must be at least 1");
  if (config.log_every < 1) return make_error("--log-every", "must be at least 1");
  if (config.imitation_updates < 0 || config.actor_critic_updates < 0) {
    return make_error("--imitation-updates / --updates", "must not be negative");
  }
  if (config.algorithm != "ppo" && config.algorithm != "a2c") {
    return make_error("--algorithm", "'" + config.algorithm + "' is not ppo or a2c");
  }
  if (config.algorithm == "ppo" &&
      (config.optimiser.ppo.epochs < 1 || config.optimiser.ppo.minibatches < 1 ||
       config.optimiser.ppo.minibatches > config.envs || !(config.optimiser.ppo.clip > 0))) {
    return make_error("--ppo-epochs / --ppo-minibatches / --ppo-clip",
                      "need epochs >= 1, 1 <= minibatches <= --envs and clip > 0");
  }
  if (config.threads < 1) return make_error("--threads", "must be at least 1");
  if (!config.environment.render) {
    return make_error("train", "the DAT agent needs rendered observations (render is off)");
  }
  return true;
}

// The variant's model config with the run's encoder, target set, image size
// and detector; a learned detector must give the appearance values it reads.
Expected<DatConfig> train_model_config(const TrainConfig& config) {
  auto dat_config = variant_config(config.preset, config.variant);
  if (!dat_config) return dat_config.error();
  if (!config.image_encoder.empty()) dat_config->image_encoder = config.image_encoder;
  if (!config.target_set.empty()) dat_config->target_set = config.target_set;
  if (!find_target_set(dat_config->target_set))
    return make_error("target_set", "'" + dat_config->target_set + "' is not a target set (" +
                                        target_set_names() + ")");
  dat_config->image_size = config.environment.render_config.width;
  const DetectorSpec detector = detector_spec_of(config.environment);
  dat_config->detector = detector.text();
  if (detector.kind == DetectorSpec::Kind::Learned) {
    auto info = read_learned_detector_info(detector.file);
    if (!info) return info.error();
    if (info->embed != dat_config->object_appearance)
      return make_error("--detector " + detector.text(),
                        "gives " + std::to_string(info->embed) +
                            " appearance values per row but the model reads " +
                            std::to_string(dat_config->object_appearance) +
                            " (train-detector --embed " +
                            std::to_string(dat_config->object_appearance) + ")");
  }
  return *dat_config;
}

// One training run of train(): its files, model, trainer and slots, set up
// (fresh or resumed) by open(), then run update by update.
class TrainingRun {
 public:
  TrainingRun(const std::vector<std::string>& scenes, const std::string& out_dir,
              const TrainConfig& config, const EnvironmentOpener& open, const Validator& validate)
      : scenes_(scenes),
        config_(config),
        open_(open),
        validate_(validate),
        dir_(out_dir),
        checkpoint_(dir_ / "checkpoint.pt"),
        best_(dir_ / "best.pt"),
        log_file_(dir_ / "log.csv"),
        run_file_(dir_ / "train.txt"),
        best_file_(dir_ / "best.txt") {
    result_.checkpoint = checkpoint_.string();
  }

  // The output folder, the encoder, the model and trainer (from the
  // checkpoint when resuming), the log and the slots.
  Expected<bool> open(const DatConfig& dat_config, bool resume);
  // Updates until the total or the stop flag.
  Expected<TrainResult> run(bool resume, const std::atomic<bool>* stop,
                            const std::function<void(const TrainProgress&)>& progress);

 private:
  Expected<bool> open_model(const DatConfig& dat_config, bool resume, const std::string& run_text);
  Expected<bool> place_scenes(std::int64_t update);
  Expected<bool> save();
  Expected<float> run_validation(std::int64_t update);
  void imitation_update(std::int64_t u, bool log_now, TrainProgress& p);
  void start_episode(std::int64_t u, int b);
  std::vector<StepInput> build_inputs(bool keep_memory);
  void rollout_step(std::int64_t u, int t, bool ppo, Rollout& r);
  void actor_critic_update(std::int64_t u, TrainProgress& p);
  Expected<bool> finish_update(bool log_now, TrainProgress& p,
                               const std::function<void(const TrainProgress&)>& progress);

  const std::vector<std::string>& scenes_;
  const TrainConfig& config_;
  const EnvironmentOpener& open_;
  const Validator& validate_;
  const Clock::time_point started_ = Clock::now();
  const fs::path dir_, checkpoint_, best_, log_file_, run_file_, best_file_;
  std::int64_t imitation_ = 0, total_ = 0;
  std::unique_ptr<ImageEncoder> encoder_;
  std::optional<DatModel> model_;
  std::optional<Trainer> trainer_;
  std::ofstream log_;
  std::vector<Slot> slots_;
  SceneGoalsByName scene_goals_;  // of every scene a slot has drawn
  float best_sr_ = -1;
  TrainResult result_;
  std::int64_t env_steps_ = 0;
  int row_episodes_ = 0, row_successes_ = 0;
  double row_return_ = 0;
};

Expected<bool> TrainingRun::open(const DatConfig& dat_config, bool resume) {
  imitation_ = dat_config.pretrain || config_.warm_start ? config_.imitation_updates : 0;
  total_ = imitation_ + config_.actor_critic_updates;
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) return make_error(dir_.string(), "cannot create the output folder: " + ec.message());
  TrainConfig recorded = config_;  // train.txt records the imitation updates that run
  recorded.imitation_updates = imitation_;
  const std::string run_text = trajectory_fields(recorded, scenes_);

  // The encoder first: making one may draw from LibTorch's RNG (module
  // initialisation before its weights are loaded), which must not shift the
  // RNG state that a resumed run restores.
  auto encoder = make_image_encoder(dat_config.image_encoder, dat_config.image_channels,
                                    dat_config.image_grid);
  if (!encoder) return encoder.error();
  encoder_ = std::move(encoder).value();
  if (auto opened = open_model(dat_config, resume, run_text); !opened) return opened;
  log_.open(log_file_, std::ios::app);
  if (!log_) return make_error(log_file_.string(), "cannot open the training log for appending");
  auto config_written =
      write_text(dir_ / "config.txt", config_to_text(dat_config) + train_config_to_text(config_));
  if (!config_written) return config_written.error();
  // machine.txt: the LibTorch, the BLAS and the batched products' kernels each session of the run
  // trained with, one line per session from the update it started at (a
  // training's last bits depend on them: docs/dat.md, "The BLAS kernels").
  {
    std::ofstream machine(dir_ / "machine.txt", resume ? std::ios::app : std::ios::trunc);
    machine << "from update " << trainer_->updates() << ": " << torch_build_info()
            << "; BLAS: " << blas_info() << "; batched products: " << batched_products_info()
            << "\n";
    if (!machine) return make_error((dir_ / "machine.txt").string(), "cannot be written");
  }

  slots_.resize(static_cast<std::size_t>(config_.envs));
  for (auto& slot : slots_)
    slot.inputs = std::make_unique<InputBuilder>(model_->config(), encoder_.get());
  return true;
}

// The model and the trainer: fresh, or from the checkpoint.
Expected<bool> TrainingRun::open_model(const DatConfig& dat_config, bool resume,
                                       const std::string& run_text) {
  if (resume) {
    if (!fs::exists(checkpoint_)) {
      return make_error(checkpoint_.string(), "no checkpoint to resume from");
    }
    auto stored = read_text(run_file_);
    if (!stored) return stored.error();
    if (*stored != run_text) {
      std::istringstream a(*stored), b(run_text);
      std::string la, lb;
      while (std::getline(a, la) && std::getline(b, lb) && la == lb) {
      }
      return make_error(run_file_.string(), "this run was made with '" + la +
                                                "' but the command asks for '" + lb +
                                                "' (start a new --out or repeat its options)");
    }
    auto model = DatModel::load(checkpoint_.string());
    if (!model) return model.error();
    if (config_to_text(model->config()) != config_to_text(dat_config)) {
      return make_error(checkpoint_.string(), "the checkpoint's model config differs from " +
                                                  config_.preset + "/" + config_.variant);
    }
    model_.emplace(std::move(model).value());
    if (auto b = read_text(best_file_)) {
      try {
        best_sr_ = std::stof(*b);
      } catch (const std::exception&) {
        return make_error(best_file_.string(), "not a number: '" + *b + "'");
      }
    }
  } else {
    if (fs::exists(checkpoint_)) {
      return make_error(checkpoint_.string(),
                        "exists: pass --resume to continue that run, or another --out");
    }
    auto model = DatModel::create(dat_config, config_.seed);
    if (!model) return model.error();
    model_.emplace(std::move(model).value());
    for (const auto& [file, text] : {std::pair{run_file_, run_text}, {log_file_, kLogHeader}}) {
      auto written = write_text(file, text);
      if (!written) return written.error();
    }
  }
  model_->set_training(true);
  trainer_.emplace(*model_, config_.optimiser);
  if (resume) {
    auto resumed = trainer_->resume(checkpoint_.string());
    if (!resumed) return resumed.error();
    auto cut = truncate_log(log_file_, trainer_->updates());
    if (!cut) return cut.error();
  }
  return true;
}

Expected<bool> TrainingRun::place_scenes(std::int64_t update) {
  const auto epoch = static_cast<std::uint64_t>(update / config_.scene_switch_updates);
  for (std::size_t b = 0; b < slots_.size(); ++b) {
    const auto index = pick(config_.seed, "scene/" + std::to_string(b), epoch, scenes_.size());
    auto loaded = load_scene(slots_[b], scenes_[index], open_, model_->config(), scene_goals_);
    if (!loaded) return loaded.error();
  }
  return true;
}

Expected<bool> TrainingRun::save() {
  log_.flush();
  if (!log_) return make_error(log_file_.string(), "cannot write the training log (disk full?)");
  auto saved = trainer_->save(checkpoint_.string());
  if (!saved) return saved.error();
  return true;
}

Expected<float> TrainingRun::run_validation(std::int64_t update) {
  auto saved = save();
  if (!saved) return saved.error();
  // Validation builds models (drawing their initial weights from LibTorch's
  // RNG); the run continues from the RNG state it saved, as a resumed run does.
  const auto rng = torch_rng_state();
  auto sr = validate_(checkpoint_.string(), update);
  set_torch_rng_state(rng);
  if (!sr) return sr.error();
  if (*sr > best_sr_) {
    best_sr_ = *sr;
    std::error_code ec;
    const fs::path tmp = best_.string() + ".tmp";
    fs::copy_file(checkpoint_, tmp, fs::copy_options::overwrite_existing, ec);
    if (!ec) fs::rename(tmp, best_, ec);
    if (ec) {
      std::error_code ignored;
      fs::remove(tmp, ignored);
      return make_error(best_.string(), "cannot write: " + ec.message());
    }
    std::ostringstream text;
    text << best_sr_ << " " << update << "\n";
    auto written = write_text(best_file_, text.str());
    if (!written) return written.error();
  }
  return *sr;
}

// Independent (state, target) samples, each from a zero memory: the expert's
// next action is the label.
void TrainingRun::imitation_update(std::int64_t u, bool log_now, TrainProgress& p) {
  std::vector<StepInput> inputs;
  std::vector<int> expert;
  std::vector<std::vector<std::uint8_t>> images;  // copies: a slot renders several samples
  std::vector<std::size_t> encode;                // samples whose features are encoded here
  int width = 0, height = 0;
  for (int k = 0; k < config_.imitation_batch; ++k) {
    Slot& slot = slots_[static_cast<std::size_t>(k) % slots_.size()];
    const std::string key = key_of(u, k);
    const int target =
        static_cast<int>(pick(config_.seed, "imitation-target/" + key, 0, slot.targets().size()));
    // A share of goal states (the expert says Done there), the rest uniform
    // over the other states: uniform sampling alone almost never shows Done.
    const bool at_goal =
        uniform(config_.seed, "imitation-goal/" + key, 0) < config_.imitation_goal_share;
    const int state = at_goal
                          ? draw_goal_state(slot, target, config_.seed, "imitation-state/" + key)
                          : draw_state(slot, target, 1, config_.seed, "imitation-state/" + key, 0);
    const int category = slot.targets()[static_cast<std::size_t>(target)];
    const auto& obs = slot.env->reset(slot.env->state_pose(state), category,
                                      keyed_random(config_.seed, "imitation-frame/" + key, 0));
    ++env_steps_;
    slot.inputs->reset(category);
    const bool cached = slot.inputs->uses_features(obs);
    // Image features: the cache's, or batched through the encoder below.
    StepInput in = cached ? slot.inputs->build(obs) : slot.inputs->build(obs, {});
    if (!cached) {
      encode.push_back(inputs.size());
      images.push_back(obs.rgb ? *obs.rgb : std::vector<std::uint8_t>{});
      width = obs.width;
      height = obs.height;
    }
    std::fill(in.tomg.begin(), in.tomg.end(), 0.0f);
    in.tomg_valid = 0;
    inputs.push_back(std::move(in));
    expert.push_back(expert_action(*slot.env, slot.distance(target), state));
  }
  if (!encode.empty()) {
    std::vector<const std::uint8_t*> pointers;
    pointers.reserve(images.size());
    for (const auto& image : images) pointers.push_back(image.empty() ? nullptr : image.data());
    auto features = encoder_->encode_batch(pointers, width, height);
    for (std::size_t k = 0; k < encode.size(); ++k)
      inputs[encode[k]].image = std::move(features[k]);
  }
  if (log_now) {
    model_->set_training(false);
    model_->reset(static_cast<int>(inputs.size()));
    const auto out = model_->step(inputs);
    int right = 0;
    for (std::size_t k = 0; k < out.size(); ++k) right += greedy_action(out[k].logits) == expert[k];
    p.imitation_accuracy = static_cast<float>(right) / static_cast<float>(out.size());
    model_->set_training(true);
  }
  p.loss = trainer_->imitation_update(inputs, expert);
}

void TrainingRun::start_episode(std::int64_t u, int b) {
  Slot& slot = slots_[static_cast<std::size_t>(b)];
  const std::string key = key_of(u, b) + "/" + std::to_string(slot.episodes++);
  slot.target = static_cast<int>(pick(config_.seed, "target/" + key, 0, slot.targets().size()));
  const int state = draw_state(slot, slot.target, 1, config_.seed, "start/" + key, 0);
  const int category = slot.targets()[static_cast<std::size_t>(slot.target)];
  slot.observation = &slot.env->reset(slot.env->state_pose(state), category,
                                      keyed_random(config_.seed, "frame/" + key, 0));
  slot.inputs->reset(category);
  slot.steps = 0;
  slot.episode_return = 0;
  model_->reset_agent(b);
}

// The inputs of every slot's current observation: precomputed features where
// the observation carries the encoder's, one batched encoder forward for the
// rest. Without keep_memory the slots' memories do not change.
std::vector<StepInput> TrainingRun::build_inputs(bool keep_memory) {
  const auto batch = static_cast<int>(slots_.size());
  std::vector<StepInput> inputs(static_cast<std::size_t>(batch));
  std::vector<int> pending;
  std::vector<const std::uint8_t*> pointers;
  for (int b = 0; b < batch; ++b) {
    Slot& slot = slots_[static_cast<std::size_t>(b)];
    const Observation& o = *slot.observation;
    if (slot.inputs->uses_features(o)) {
      if (keep_memory) {
        inputs[static_cast<std::size_t>(b)] = slot.inputs->build(o);
      } else {
        InputBuilder copy = *slot.inputs;  // a throwaway: the memory must not change
        inputs[static_cast<std::size_t>(b)] = copy.build(o);
      }
      continue;
    }
    pending.push_back(b);
    pointers.push_back(o.rgb && !o.rgb->empty() ? o.rgb->data() : nullptr);
  }
  if (!pending.empty()) {
    const Observation& first = *slots_[static_cast<std::size_t>(pending.front())].observation;
    auto features = encoder_->encode_batch(pointers, first.width, first.height);
    for (std::size_t k = 0; k < pending.size(); ++k) {
      Slot& slot = slots_[static_cast<std::size_t>(pending[k])];
      if (keep_memory) {
        inputs[static_cast<std::size_t>(pending[k])] =
            slot.inputs->build(*slot.observation, std::move(features[k]));
      } else {
        InputBuilder copy = *slot.inputs;
        inputs[static_cast<std::size_t>(pending[k])] =
            copy.build(*slot.observation, std::move(features[k]));
      }
    }
  }
  return inputs;
}

// Step t of the rollout in every slot; an episode that ends starts the next.
void TrainingRun::rollout_step(std::int64_t u, int t, bool ppo, Rollout& r) {
  const auto batch = static_cast<int>(slots_.size());
  auto inputs = build_inputs(true);
  const auto out = model_->step(inputs);
  std::vector<int> actions(static_cast<std::size_t>(batch));
  std::vector<float> rewards(static_cast<std::size_t>(batch));
  std::vector<bool> done(static_cast<std::size_t>(batch));
  std::vector<float> log_probs, values;
  if (ppo) {
    log_probs.resize(static_cast<std::size_t>(batch));
    values.resize(static_cast<std::size_t>(batch));
  }
  for (int b = 0; b < batch; ++b) {
    Slot& slot = slots_[static_cast<std::size_t>(b)];
    const auto& logits = out[static_cast<std::size_t>(b)].logits;
    const int a = sample_action(logits, uniform(config_.seed, "action/" + key_of(u, b), t));
    if (ppo) {
      log_probs[static_cast<std::size_t>(b)] = log_probability(logits, a);
      values[static_cast<std::size_t>(b)] = out[static_cast<std::size_t>(b)].value;
    }
    slot.inputs->record_action(a);
    slot.observation = &slot.env->step(static_cast<Action>(a));
    ++env_steps_;
    ++slot.steps;
    const StepTruth& truth = slot.env->truth();
    const float reward = step_reward(config_.reward, static_cast<Action>(a), truth);
    const bool success = step_succeeded(truth);
    slot.episode_return += reward;
    const bool ended = truth.done || slot.steps >= config_.episode_steps;
    actions[static_cast<std::size_t>(b)] = a;
    rewards[static_cast<std::size_t>(b)] = reward;
    done[static_cast<std::size_t>(b)] = ended;
    if (ended) {
      ++row_episodes_;
      row_successes_ += success;
      row_return_ += slot.episode_return;
      start_episode(u, b);
    }
  }
  r.inputs.push_back(std::move(inputs));
  r.actions.push_back(std::move(actions));
  r.rewards.push_back(std::move(rewards));
  r.done.push_back(std::move(done));
  if (ppo) {
    r.log_probs.push_back(std::move(log_probs));
    r.values.push_back(std::move(values));
  }
}

// A rollout of rollout_steps in every slot from fresh episodes, then one PPO
// or A2C update.
void TrainingRun::actor_critic_update(std::int64_t u, TrainProgress& p) {
  const auto batch = static_cast<int>(slots_.size());
  const bool ppo = config_.algorithm == "ppo";
  // PPO collects and updates with dropout off, so the behaviour policy is the
  // one its ratio compares with; A2C keeps the paper's training mode.
  model_->set_training(!ppo);
  model_->reset(batch);
  for (int b = 0; b < batch; ++b) {
    slots_[static_cast<std::size_t>(b)].episodes = 0;
    start_episode(u, b);
  }
  trainer_->begin_rollout();
  Rollout r;
  for (int t = 0; t < config_.rollout_steps; ++t) rollout_step(u, t, ppo, r);
  // Bootstrap the episodes still running with the critic's value (the next
  // update starts fresh episodes anyway, so the memory is not kept).
  const auto values = model_->step(build_inputs(false));
  r.bootstrap_value.resize(static_cast<std::size_t>(batch));
  for (int b = 0; b < batch; ++b) {
    r.bootstrap_value[static_cast<std::size_t>(b)] =
        r.done.back()[static_cast<std::size_t>(b)] ? 0.0f
                                                   : values[static_cast<std::size_t>(b)].value;
  }
  const auto stats = ppo ? trainer_->ppo_update(r) : trainer_->actor_critic_update(r);
  model_->set_training(true);
  p.loss = stats.loss;
  p.policy_loss = stats.policy_loss;
  p.value_loss = stats.value_loss;
  p.entropy = stats.entropy;
}

// After an update: the checkpoint, the validation and the log row when due.
Expected<bool> TrainingRun::finish_update(
    bool log_now, TrainProgress& p, const std::function<void(const TrainProgress&)>& progress) {
  const std::int64_t done_updates = trainer_->updates();
  if (done_updates % config_.checkpoint_every == 0 || done_updates == total_) {
    auto saved = save();
    if (!saved) return saved.error();
  }
  if (validate_ && ((config_.validate_every > 0 && done_updates % config_.validate_every == 0) ||
                    done_updates == total_)) {
    auto sr = run_validation(done_updates);
    if (!sr) return sr.error();
    p.validation_sr = *sr;
    result_.last_validation_sr = *sr;
  }
  if (log_now || p.validation_sr >= 0) {
    p.episodes = row_episodes_;
    p.episode_reward = row_episodes_ ? static_cast<float>(row_return_ / row_episodes_) : 0.0f;
    p.episode_success =
        row_episodes_ ? static_cast<float>(row_successes_) / static_cast<float>(row_episodes_) : -1;
    row_episodes_ = row_successes_ = 0;
    row_return_ = 0;
    // Steps of the whole run (a resumed one included): fixed by the update count.
    p.env_steps =
        std::min(done_updates, imitation_) * config_.imitation_batch +
        std::max<std::int64_t>(0, done_updates - imitation_) * config_.envs * config_.rollout_steps;
    p.elapsed_s = std::chrono::duration<double>(Clock::now() - started_).count();
    p.steps_per_second = p.elapsed_s > 0 ? static_cast<double>(env_steps_) / p.elapsed_s : 0;
    log_ << log_row(p);
    log_.flush();
    if (!log_) return make_error(log_file_.string(), "cannot write the training log (disk full?)");
    if (progress) progress(p);
  }
  return true;
}

Expected<TrainResult> TrainingRun::run(bool resume, const std::atomic<bool>* stop,
                                       const std::function<void(const TrainProgress&)>& progress) {
  // A run killed during a validation (its checkpoint saved, best.pt and
  // best.txt not yet written) resumes after that update: validate its
  // checkpoint again, so that best.pt is the one the uninterrupted run keeps.
  // A validation that did finish gives the same SR again and changes nothing.
  if (resume && validate_) {
    const std::int64_t u = trainer_->updates();
    if (u > 0 && ((config_.validate_every > 0 && u % config_.validate_every == 0) || u == total_)) {
      auto sr = run_validation(u);
      if (!sr) return sr.error();
      result_.last_validation_sr = *sr;
    }
  }
  while (trainer_->updates() < total_) {
    const std::int64_t u = trainer_->updates();
    auto placed = place_scenes(u);
    if (!placed) return placed.error();
    const bool imitating = u < imitation_;
    trainer_->set_learning_rate(imitating ? config_.imitation_learning_rate
                                          : config_.optimiser.learning_rate);
    TrainProgress p;
    p.update = u + 1;
    p.total_updates = total_;
    p.phase = imitating ? "imitation" : "actor-critic";
    const bool log_now = (u + 1) % config_.log_every == 0 || u + 1 == total_;
    if (imitating) {
      imitation_update(u, log_now, p);
    } else {
      actor_critic_update(u, p);
    }
    auto finished = finish_update(log_now, p, progress);
    if (!finished) return finished.error();
    if (stop && stop->load() && trainer_->updates() < total_) {
      auto saved = save();
      if (!saved) return saved.error();
      result_.stopped = true;
      break;
    }
  }
  if (trainer_->updates() >= total_ && !fs::exists(checkpoint_)) {
    auto saved = save();  // a resume of a finished run: nothing to do but keep the file
    if (!saved) return saved.error();
  }
  result_.updates = trainer_->updates();
  if (best_sr_ >= 0) result_.best = best_.string();
  return result_;
}

}  // namespace

Expected<TrainResult> train(const std::vector<std::string>& scenes, const std::string& out_dir,
                            const TrainConfig& config, bool resume, const EnvironmentOpener& open,
                            const Validator& validate, const std::atomic<bool>* stop,
                            const std::function<void(const TrainProgress&)>& progress) {
  if (auto ok = check_train_config(config, scenes.size()); !ok) return ok.error();
  const ScopedTorchThreads threads(config.threads);
  auto dat_config = train_model_config(config);
  if (!dat_config) return dat_config.error();
  TrainingRun run(scenes, out_dir, config, open, validate);
  if (auto opened = run.open(*dat_config, resume); !opened) return opened.error();
  return run.run(resume, stop, progress);
}

}  // namespace datnav::dat
