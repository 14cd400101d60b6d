// train: imitation pretraining then actor-critic of a DAT variant (LibTorch builds only).
#include <atomic>
#include <csignal>
#include <iostream>

#include "commands.h"
#include "common.h"
#include "datnav/experiments/training_session.h"

namespace datnav::cli {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_train_interrupt(int) { g_stop = true; }

struct TrainArgs {
  bool quiet = false;
  TrainingSession session;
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

// The reinforcement phase's optimiser flags.
void add_optimiser_options(CLI::App* command, dat::TrainConfig& c) {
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
}

// Checkpoints, validation and logging.
void add_validation_options(CLI::App* command, TrainingSession& session) {
  auto& c = session.config;
  command->add_option("--checkpoint-every", c.checkpoint_every, "Updates between checkpoints")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  command
      ->add_option("--val-every", c.validate_every,
                   "Updates between validation runs (0: only at the end)")
      ->check(CLI::Range(0, 100000000))
      ->capture_default_str();
  command
      ->add_option("--val-per-type", session.val_per_type,
                   "Validation episodes per room type (val split; 0: no validation)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  command
      ->add_option("--val-episodes", session.val_episodes,
                   "Validation episode file (val split) instead of drawing --val-per-type")
      ->check(CLI::ExistingFile);
  command->add_option("--val-workers", session.val_workers, "Worker threads of validation runs")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  command->add_option("--log-every", c.log_every, "Updates between log rows")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  command->add_flag("--warm-start", session.warm_start,
                    "Imitation updates even for a variant without Pretrain (the equal-start "
                    "protocol of datnav reproduce: every row starts from an imitation warm start)");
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
  auto& session = args->session;
  auto& c = session.config;
  command->add_option("--scenes", session.scenes, "Scene library (gen-scenes output)")->required();
  command->add_option("--out", session.out, "Run folder (created)")->required();
  command->add_flag("--resume", session.resume, "Continue the run in --out from its checkpoint");
  command->add_option("--cache", session.cache,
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
  add_optimiser_options(command, c);
  command->add_option("--size", session.size, "Rendered image width and height, pixels")
      ->check(CLI::Range(16, 2048))
      ->capture_default_str();
  command->add_option("--device", session.device, "EGL device: auto, cpu, N or cuda:N")
      ->capture_default_str();
  add_cull_back_faces_flag(*command, session.cull_back_faces);
  add_detector_option(*command, session.detector);
  add_validation_options(command, session);
  command->add_flag("--quiet", args->quiet, "No progress lines");

  return [args, command]() {
    TrainingSession& session = args->session;
    session.given.imitation_updates = command->count("--imitation-updates") > 0;
    session.given.learning_rate = command->count("--lr") > 0;
    session.given.gae_lambda = command->count("--gae-lambda") > 0;
    session.given.max_grad_norm = command->count("--max-grad-norm") > 0;
    session.given.envs = command->count("--envs") > 0;
    session.given.val_per_type = command->count("--val-per-type") > 0;
    TrainingCallbacks callbacks;
    callbacks.stop = &g_stop;
    callbacks.starting = [] {
      std::signal(SIGINT, on_train_interrupt);
      std::signal(SIGTERM, on_train_interrupt);
    };
    if (!args->quiet) {
      callbacks.progress = print_progress;
      callbacks.notice = [](const std::string& line) { std::cerr << line << "\n"; };
    }
    auto result = run_training_session(session, callbacks);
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
