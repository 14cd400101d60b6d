#include "datnav/experiments/training_session.h"

#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>

#include "datnav/env/cached_environment.h"
#include "datnav/eval/episodes.h"
#include "datnav/eval/runner.h"
#include "datnav/nav/world.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;

// The variant's rules and the defaults of flags not given; the environment
// the session asks for. Returns the image encoder spec of the run.
Expected<std::string> complete_config(TrainingSession& session) {
  auto& config = session.config;
  auto variant = dat::variant_config(config.preset, config.variant);
  if (!variant) return variant.error();
  if (!variant->pretrain && !session.warm_start && session.given.imitation_updates &&
      config.imitation_updates > 0) {
    return make_error("--imitation-updates",
                      config.variant +
                          " has no Pretrain (it learns by reinforcement alone, as in the paper's "
                          "table); drop the flag, or pass --warm-start (the equal-start protocol "
                          "of datnav reproduce)");
  }
  if (!variant->pretrain && !session.warm_start) config.imitation_updates = 0;
  // PPO's defaults where the flags are not given (the A2C ones are the authors').
  if (config.algorithm == "ppo") {
    if (!session.given.learning_rate) config.optimiser.learning_rate = 1e-3f;
    if (!session.given.gae_lambda) config.optimiser.gae_lambda = 0.95f;
    if (!session.given.max_grad_norm) config.optimiser.max_grad_norm = 0.5f;
  }
  // A cache steps 64 environments as cheaply as a live run steps 8.
  if (!session.given.envs && !session.cache.empty()) config.envs = 64;
  config.warm_start = session.warm_start;
  const std::string encoder_spec =
      config.image_encoder.empty() ? variant->image_encoder : config.image_encoder;
  config.environment.render = true;
  config.environment.render_config.set_image_size(session.size);
  config.environment.render_config.egl.device = session.device;
  config.environment.render_config.cull_back_faces = session.cull_back_faces;
  config.environment.detector.seed = config.seed;
  auto spec = parse_detector_spec(session.detector);
  if (!spec) return spec.error();
  apply_detector_spec(*spec, config.environment);
  return encoder_spec;
}

struct SplitScenes {
  std::vector<std::string> train;  // scene folders
  std::vector<SceneEntry> val;
};

// The library's train and val scenes; the model's target set is the train
// split's (one set per run, since the detector rows and the target one-hot
// follow it).
Expected<SplitScenes> split_scenes(const std::string& scenes, dat::TrainConfig& config) {
  auto library = discover_scenes(scenes);
  if (!library) return library.error();
  SplitScenes split;
  for (const auto& s : *library) {
    if (s.split == "train") split.train.push_back(s.path);
    if (s.split == "val") split.val.push_back(s);
  }
  if (split.train.empty())
    return make_error(scenes, "no scene of the train split (floorplans 1-20)");
  for (const auto& s : *library) {
    if (s.split != "train") continue;
    const std::string set(target_set_of_room_type(s.room_type).name);
    if (config.target_set.empty()) {
      config.target_set = set;
    } else if (config.target_set != set) {
      return make_error(scenes, "the train split mixes target sets (" + config.target_set +
                                    " and " + set + ", from " + s.scene_id +
                                    "); train on single rooms or on apartments, not both");
    }
  }
  return split;
}

// Environments of the training slots: on the cache, each scene's tables read
// once and shared by the slots on it; live, the slots on one scene share its World.
dat::EnvironmentOpener environment_opener(const EnvironmentConfig& env_config,
                                          const std::string& cache) {
  auto caches = std::make_shared<std::map<std::string, std::shared_ptr<const StateCache>>>();
  auto worlds = std::make_shared<WorldShare>();
  return [env_config, cache, caches,
          worlds](const std::string& scene) -> Expected<std::unique_ptr<EnvironmentInterface>> {
    if (!cache.empty()) {
      const auto id = fs::path(scene).filename().string();
      auto it = caches->find(id);
      if (it == caches->end()) {
        auto read = read_state_cache((fs::path(cache) / id).string());
        if (!read) return read.error();
        auto loaded = load_cache_tables(*read, env_config);
        if (!loaded) return loaded.error();
        it = caches->emplace(id, std::make_shared<const StateCache>(std::move(read).value())).first;
      }
      return make_cached_environment(it->second, env_config);
    }
    auto world = worlds->open(scene);
    if (!world) return world.error();
    return open_live_environment(std::move(world).value(), env_config);
  };
}

// The validation run: the checkpoint's SR on the val episodes (drawn once
// into the run folder unless a file is given), its records under OUT/val/.
// Empty when there is nothing to validate on.
Expected<dat::Validator> validator(const TrainingSession& session,
                                   const std::vector<SceneEntry>& val_scenes,
                                   const EnvironmentConfig& env_config,
                                   const TrainingCallbacks& callbacks) {
  const std::string val_file = session.val_episodes.empty()
                                   ? (fs::path(session.out) / "val_episodes.json.gz").string()
                                   : session.val_episodes;
  if ((session.val_per_type <= 0 && session.val_episodes.empty()) || val_scenes.empty()) {
    if (callbacks.notice) {
      callbacks.notice("datnav: no validation (no val-split scene in " + session.scenes +
                       " or --val-per-type 0)");
    }
    return dat::Validator{};
  }
  if (!fs::exists(val_file)) {
    EpisodeGenConfig gen;
    gen.split = "val";
    gen.per_type = session.val_per_type;
    gen.seed = session.config.seed;
    auto episodes = generate_episodes(val_scenes, gen);
    if (!episodes) return episodes.error();
    auto written = write_episodes(*episodes, val_file, gen);
    if (!written) return written.error();
  }
  return dat::Validator([scenes_dir = session.scenes, out = session.out, val_file, env_config,
                         workers = session.val_workers, cache = session.cache,
                         seed = session.config.seed](const std::string& checkpoint,
                                                     std::int64_t update) -> Expected<float> {
    RunConfig run;
    run.scenes_dir = scenes_dir;
    run.episodes_file = val_file;
    run.agent = "dat:" + checkpoint;
    run.cache_dir = cache;
    fs::create_directories(fs::path(out) / "val");
    char name[64];
    std::snprintf(name, sizeof name, "update_%08lld.jsonl", static_cast<long long>(update));
    run.out = (fs::path(out) / "val" / name).string();
    fs::remove(run.out);
    run.workers = workers;
    run.seed = seed;
    run.environment = env_config;
    auto summary = run_evaluation(run, nullptr);
    if (!summary) return summary.error();
    return summary->finished
               ? static_cast<float>(summary->successes) / static_cast<float>(summary->finished)
               : 0.0f;
  });
}

}  // namespace

Expected<dat::TrainResult> run_training_session(TrainingSession session,
                                                const TrainingCallbacks& callbacks) {
  auto encoder_spec = complete_config(session);
  if (!encoder_spec) return encoder_spec.error();
  auto& config = session.config;
  auto scenes = split_scenes(session.scenes, config);
  if (!scenes) return scenes.error();
  // On a cache built with the model's encoder (datnav cache --features SPEC),
  // its features replace the images and the encoder.
  if (!session.cache.empty()) config.environment.cached_features_spec = *encoder_spec;
  const auto env_config = config.environment;
  const dat::EnvironmentOpener open = environment_opener(env_config, session.cache);

  std::error_code ec;
  fs::create_directories(session.out, ec);
  // On a cache, validation defaults to the full val split (250 episodes per
  // room type, as the test set): cheap there, and fine enough to choose a checkpoint.
  if (!session.cache.empty() && !session.given.val_per_type) session.val_per_type = 250;
  auto validate = validator(session, scenes->val, env_config, callbacks);
  if (!validate) return validate.error();

  if (callbacks.starting) callbacks.starting();
  if (callbacks.notice) {
    callbacks.notice("training " + config.preset + "/" + config.variant + " on " +
                     std::to_string(scenes->train.size()) + " scenes with " +
                     std::to_string(config.envs) + " environments -> " + session.out);
  }
  return dat::train(scenes->train, session.out, config, session.resume, open, *validate,
                    callbacks.stop, callbacks.progress);
}

}  // namespace datnav
