// train: imitation pretraining then actor-critic of a DAT variant (LibTorch builds only).
#include <atomic>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <map>

#include "commands.h"
#include "common.h"
#include "datnav/dat/training.h"
#include "datnav/env/cached_environment.h"
#include "datnav/eval/episodes.h"
#include "datnav/eval/runner.h"
#include "datnav/nav/world.h"

namespace datnav::cli {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_train_interrupt(int) { g_stop = true; }

struct TrainArgs {
  std::string detector = "oracle";
  std::string scenes;
  std::string out;
  std::string cache;
  bool resume = false;
  bool quiet = false;
  bool warm_start = false;
  int val_per_type = 5;
  std::string val_episodes;
  int val_workers = 1;
  int size = 128;
  std::string device = "auto";
  bool cull_back_faces = false;
  dat::TrainConfig config;
};

void print_progress(const dat::TrainProgress& p) {
  std::cerr << "[" << p.phase << " " << p.update << "/" << p.total_updates << "] loss " << p.loss;
  if (p.imitation_accuracy >= 0) std::cerr << ", expert agreement " << p.imitation_accuracy;
  if (p.phase != "imitation") {
    std::cerr << ", entropy " << p.entropy << ", " << p.episodes << " episodes";
    if (p.episode_success >= 0) {
      std::cerr << " (return " << p.episode_reward << ", success " << p.episode_success << ")";
    }
  }
  if (p.validation_sr >= 0) std::cerr << ", validation SR " << 100 * p.validation_sr << "%";
  std::cerr << ", " << static_cast<long>(p.steps_per_second) << " env steps/s, "
            << static_cast<long>(p.elapsed_s) << " s\n";
}

}  // namespace

Runner add_train(CLI::App& app) {
  auto* command = app.add_subcommand(
      "train",
      "Train a DAT variant on the training split of a scene library: imitation pretraining of "
      "search thinking on the shortest-path expert, then advantage actor-critic (A2C over "
      "--envs environments stepped together). Writes OUT/checkpoint.pt (use with --agent "
      "dat:OUT/checkpoint.pt), OUT/best.pt (best validation SR), OUT/log.csv; Ctrl-C saves a "
      "checkpoint, --resume continues exactly");
  auto args = std::make_shared<TrainArgs>();
  auto& c = args->config;
  command->add_option("--scenes", args->scenes, "Scene library (gen-scenes output)")->required();
  command->add_option("--out", args->out, "Run folder (created)")->required();
  command->add_flag("--resume", args->resume, "Continue the run in --out from its checkpoint");
  command->add_option("--cache", args->cache,
                      "State cache (datnav cache) of the --scenes library: environments by "
                      "table lookup instead of physics and rendering (--size must be the cache's)");
  command->add_option("--preset", c.preset, "Model sizes: cpu | paper")->capture_default_str();
  command
      ->add_option("--variant", c.variant, "dat, ablation-1..9, tamsa-..., ... (dat-init --help)")
      ->capture_default_str();
  command->add_option("--image-encoder", c.image_encoder,
                      "Image encoder spec (default: the preset's)");
  command->add_option("--seed", c.seed, "Seed of every random draw")->capture_default_str();
  command
      ->add_option("--envs", c.envs,
                   "Environments stepped together (default: 64 with --cache, else 8)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  command->add_option("--rollout", c.rollout_steps, "Steps per environment per update")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  command->add_option("--episode-steps", c.episode_steps, "Training episode limit")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  command
      ->add_option("--imitation-updates", c.imitation_updates,
                   "Imitation (pretraining) updates; 0 for none")
      ->check(CLI::Range(0, 100000000))
      ->capture_default_str();
  command->add_option("--imitation-batch", c.imitation_batch, "Samples per imitation update")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  command
      ->add_option("--imitation-lr", c.imitation_learning_rate,
                   "Adam learning rate of the imitation phase")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command
      ->add_option("--imitation-goal-share", c.imitation_goal_share,
                   "Share of imitation samples drawn at goal states (expert: Done)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  command->add_option("--updates", c.actor_critic_updates, "Actor-critic updates")
      ->check(CLI::Range(0, 100000000))
      ->capture_default_str();
  command
      ->add_option("--scene-switch", c.scene_switch_updates,
                   "Updates an environment keeps its scene")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  command
      ->add_option("--lr", c.optimiser.learning_rate,
                   "Adam learning rate of the reinforcement phase (default: 1e-3 with ppo, the "
                   "authors' 1e-4 with a2c)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command->add_option("--entropy", c.optimiser.entropy_weight, "Entropy weight")
      ->capture_default_str();
  command
      ->add_option("--algorithm", c.algorithm,
                   "Reinforcement learning: ppo (clipped objective, GAE, epochs x minibatches) or "
                   "a2c (one advantage actor-critic step per rollout, the paper's A3C analogue)")
      ->check(CLI::IsMember({"ppo", "a2c"}))
      ->capture_default_str();
  command->add_option("--ppo-epochs", c.optimiser.ppo.epochs, "PPO passes over each rollout")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  command
      ->add_option("--ppo-minibatches", c.optimiser.ppo.minibatches,
                   "PPO minibatches per epoch (groups of whole environment sequences)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  command->add_option("--ppo-clip", c.optimiser.ppo.clip, "PPO ratio clip epsilon")
      ->check(CLI::Range(0.001, 10.0))
      ->capture_default_str();
  command->add_option("--gamma", c.optimiser.gamma, "Discount factor")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  command
      ->add_option("--gae-lambda", c.optimiser.gae_lambda,
                   "GAE lambda (default: 0.95 with ppo, the authors' tau 1.0 with a2c)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  command
      ->add_option("--max-grad-norm", c.optimiser.max_grad_norm,
                   "Gradient norm clip (default: 0.5 with ppo, the authors' 100 with a2c)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  command
      ->add_option("--threads", c.threads,
                   "LibTorch threads of the learner (1 gives bit-identical runs everywhere)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  command->add_option("--size", args->size, "Rendered image width and height, pixels")
      ->check(CLI::Range(16, 2048))
      ->capture_default_str();
  command->add_option("--device", args->device, "EGL device: auto, cpu, N or cuda:N")
      ->capture_default_str();
  add_cull_back_faces_flag(*command, args->cull_back_faces);
  add_detector_option(*command, args->detector);
  command->add_option("--checkpoint-every", c.checkpoint_every, "Updates between checkpoints")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  command
      ->add_option("--val-every", c.validate_every,
                   "Updates between validation runs (0: only at the end)")
      ->check(CLI::Range(0, 100000000))
      ->capture_default_str();
  command
      ->add_option("--val-per-type", args->val_per_type,
                   "Validation episodes per room type (val split; 0: no validation)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  command
      ->add_option("--val-episodes", args->val_episodes,
                   "Validation episode file (val split) instead of drawing --val-per-type")
      ->check(CLI::ExistingFile);
  command->add_option("--val-workers", args->val_workers, "Worker threads of validation runs")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  command->add_option("--log-every", c.log_every, "Updates between log rows")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  command->add_flag("--warm-start", args->warm_start,
                    "Imitation updates even for a variant without Pretrain (the equal-start "
                    "protocol of datnav reproduce: every row starts from an imitation warm start)");
  command->add_flag("--quiet", args->quiet, "No progress lines");

  return [args, command]() {
    auto& config = args->config;
    auto variant = dat::variant_config(config.preset, config.variant);
    if (!variant) return fail(variant.error().message);
    if (!variant->pretrain && !args->warm_start && command->count("--imitation-updates") > 0 &&
        config.imitation_updates > 0) {
      return fail("--imitation-updates: " + config.variant +
                  " has no Pretrain (it learns by reinforcement alone, as in the paper's table); "
                  "drop the flag, or pass --warm-start (the equal-start protocol of datnav "
                  "reproduce)");
    }
    if (!variant->pretrain && !args->warm_start) config.imitation_updates = 0;
    // PPO's defaults where the flags are not given (the A2C ones are the authors').
    if (config.algorithm == "ppo") {
      if (command->count("--lr") == 0) config.optimiser.learning_rate = 1e-3f;
      if (command->count("--gae-lambda") == 0) config.optimiser.gae_lambda = 0.95f;
      if (command->count("--max-grad-norm") == 0) config.optimiser.max_grad_norm = 0.5f;
    }
    // A cache steps 64 environments as cheaply as a live run steps 8.
    if (command->count("--envs") == 0 && !args->cache.empty()) config.envs = 64;
    config.warm_start = args->warm_start;
    const std::string encoder_spec =
        config.image_encoder.empty() ? variant->image_encoder : config.image_encoder;
    config.environment.render = true;
    config.environment.render_config.width = args->size;
    config.environment.render_config.height = args->size;
    config.environment.render_config.egl.device = args->device;
    config.environment.render_config.cull_back_faces = args->cull_back_faces;
    config.environment.detector.seed = config.seed;
    if (auto spec = apply_detector_option(args->detector, config.environment); !spec)
      return fail(spec.error().message);

    auto library = discover_scenes(args->scenes);
    if (!library) return fail(library.error().message);
    std::vector<std::string> train_scenes;
    std::vector<SceneEntry> val_scenes;
    for (const auto& s : *library) {
      if (s.split == "train") train_scenes.push_back(s.path);
      if (s.split == "val") val_scenes.push_back(s);
    }
    if (train_scenes.empty()) {
      return fail(args->scenes + ": no scene of the train split (floorplans 1-20)");
    }
    // The model's target set is the training scenes' (their room types'): one
    // set per run, since the detector rows and the target one-hot follow it.
    for (const auto& s : *library) {
      if (s.split != "train") continue;
      const std::string set(target_set_of_room_type(s.room_type).name);
      if (config.target_set.empty()) {
        config.target_set = set;
      } else if (config.target_set != set) {
        return fail(args->scenes + ": the train split mixes target sets (" + config.target_set +
                    " and " + set + ", from " + s.scene_id +
                    "); train on single rooms or on apartments, not both");
      }
    }

    // On a cache built with the model's encoder (datnav cache --features SPEC),
    // its features replace the images and the encoder.
    if (!args->cache.empty()) config.environment.cached_features_spec = encoder_spec;
    const auto env_config = config.environment;
    const std::string cache = args->cache;
    // Each scene's cache is read once and shared by the slots that use it.
    auto caches = std::make_shared<std::map<std::string, std::shared_ptr<const StateCache>>>();
    // Live, the slots on one scene share its World.
    auto worlds = std::make_shared<WorldShare>();
    dat::EnvironmentOpener open =
        [env_config, cache, caches,
         worlds](const std::string& scene) -> Expected<std::unique_ptr<EnvironmentInterface>> {
      if (!cache.empty()) {
        const auto id = std::filesystem::path(scene).filename().string();
        auto it = caches->find(id);
        if (it == caches->end()) {
          auto read = read_state_cache((std::filesystem::path(cache) / id).string());
          if (!read) return read.error();
          auto loaded = load_cache_tables(*read, env_config);
          if (!loaded) return loaded.error();
          it = caches->emplace(id, std::make_shared<const StateCache>(std::move(read).value()))
                   .first;
        }
        return make_cached_environment(it->second, env_config);
      }
      auto world = worlds->open(scene);
      if (!world) return world.error();
      return open_live_environment(std::move(world).value(), env_config);
    };

    // The validation slice: val-split episodes, drawn once and kept in the run folder.
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(args->out, ec);
    const std::string val_file = args->val_episodes.empty()
                                     ? (fs::path(args->out) / "val_episodes.json.gz").string()
                                     : args->val_episodes;
    dat::Validator validate;
    // On a cache, validation defaults to the full val split (250 episodes per
    // room type, as the test set): cheap there, and fine enough to choose a checkpoint.
    if (!args->cache.empty() && command->count("--val-per-type") == 0) args->val_per_type = 250;
    if ((args->val_per_type > 0 || !args->val_episodes.empty()) && !val_scenes.empty()) {
      if (!fs::exists(val_file)) {
        EpisodeGenConfig gen;
        gen.split = "val";
        gen.per_type = args->val_per_type;
        gen.seed = config.seed;
        auto episodes = generate_episodes(val_scenes, gen);
        if (!episodes) return fail(episodes.error().message);
        auto written = write_episodes(*episodes, val_file, gen);
        if (!written) return fail(written.error().message);
      }
      const std::string scenes_dir = args->scenes, out = args->out;
      const int workers = args->val_workers;
      validate = [scenes_dir, out, val_file, env_config, workers, cache, seed = config.seed](
                     const std::string& checkpoint, std::int64_t update) -> Expected<float> {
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
      };
    } else if (!args->quiet) {
      std::cerr << "datnav: no validation (no val-split scene in " << args->scenes
                << " or --val-per-type 0)\n";
    }

    std::signal(SIGINT, on_train_interrupt);
    std::signal(SIGTERM, on_train_interrupt);
    std::function<void(const dat::TrainProgress&)> progress;
    if (!args->quiet) progress = print_progress;
    if (!args->quiet) {
      std::cerr << "training " << config.preset << "/" << config.variant << " on "
                << train_scenes.size() << " scenes with " << config.envs << " environments -> "
                << args->out << "\n";
    }
    auto result = dat::train(train_scenes, args->out, config, args->resume, open, validate, &g_stop,
                             progress);
    if (!result) return fail(result.error().message);
    std::cerr << (result->stopped ? "stopped" : "finished") << " after " << result->updates
              << " updates; checkpoint " << result->checkpoint;
    if (!result->best.empty()) std::cerr << ", best " << result->best;
    if (result->last_validation_sr >= 0) {
      std::cerr << ", last validation SR " << 100 * result->last_validation_sr << "%";
    }
    std::cerr << "\n";
    if (result->stopped) {
      std::cerr << "datnav: interrupted; continue with the same command and --resume\n";
      return 130;
    }
    return 0;
  };
}

}  // namespace datnav::cli
