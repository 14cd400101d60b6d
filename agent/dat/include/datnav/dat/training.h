// `datnav train`: imitation pretraining of search thinking on the
// shortest-path expert, then batched advantage actor-critic (A2C) on the
// training scenes, with periodic checkpoints, a CSV log, validation SR and an
// exact --resume. Torch-free façade over DatModel and Trainer.
//
// Determinism: every random draw (scene of an environment slot, episode start
// and target, sampled action, imitation sample) comes from a counter-based RNG
// keyed by (seed, update, slot, counter), and every actor-critic update starts
// fresh episodes in all slots, so the state of a run between two updates is
// the trainer checkpoint alone: a resumed run continues exactly as an
// uninterrupted one (LibTorch's own RNG, used by dropout, is in the checkpoint).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "datnav/base/expected.h"
#include "datnav/dat/updates.h"
#include "datnav/env/environment.h"
#include "datnav/env/task.h"

namespace datnav::dat {

struct TrainConfig {
  std::string preset = "cpu";   // DatConfig preset (config.h)
  std::string variant = "dat";  // DatConfig variant
  std::string image_encoder;    // encoder spec; empty: the preset's
  // Target set of a fresh model (categories.h): "ai2thor" (22) or "robothor"
  // (13); empty: ai2thor. Every training scene must use it.
  std::string target_set;
  std::uint64_t seed = 1;

  int envs = 8;                           // environments stepped together (the A2C batch)
  int rollout_steps = 32;                 // steps per environment per reinforcement update
  int episode_steps = 30;                 // training episode limit
  int scene_switch_updates = 10;          // an environment keeps its scene this many updates
  std::int64_t imitation_updates = 300;   // 0, or a variant with pretrain=false: none
  bool warm_start = false;                // imitation even when the variant has pretrain=false
  int imitation_batch = 32;               // (state, target) samples per imitation update
  float imitation_learning_rate = 1e-3f;  // Adam's rate in the imitation phase
  float imitation_goal_share = 0.2f;      // share of samples drawn at goal states (expert: Done)
  std::int64_t actor_critic_updates = 300;
  // "ppo" (clipped objective, GAE, epochs x minibatches; optimiser.ppo) or
  // "a2c" (one step of advantage actor-critic per rollout, the paper's A3C analogue).
  std::string algorithm = "ppo";
  int threads = 1;  // LibTorch intra-op threads (1: bit-identical runs on any machine)

  TaskReward reward;  // sim/task.h: +5 success, -0.01 a step, +0.01 a MoveAhead that moved

  int checkpoint_every = 50;  // updates (imitation and actor-critic counted together)
  int validate_every = 100;   // updates; 0: only at the end
  int log_every = 10;         // updates between CSV rows
  TrainerOptions optimiser;
  EnvironmentConfig environment;  // render size etc. (render must be on)
};

// One CSV row / progress report.
struct TrainProgress {
  std::string phase;  // "imitation" or "actor-critic"
  std::int64_t update = 0, total_updates = 0;
  float loss = 0, policy_loss = 0, value_loss = 0, entropy = 0;
  float imitation_accuracy = -1;  // share of samples whose argmax is the expert's action
  int episodes = 0;               // training episodes ended since the last row
  float episode_reward = 0;       // their mean return
  float episode_success = -1;     // their success rate (-1 when none ended)
  float validation_sr = -1;       // -1 when not validated at this update
  std::int64_t env_steps = 0;     // environment steps of the run (imitation renders included)
  double steps_per_second = 0;    // of this process (since it started or resumed)
  double elapsed_s = 0;
};

struct TrainResult {
  std::string checkpoint;  // latest training checkpoint (also a plain model checkpoint)
  std::string best;        // best validation SR so far ("" without validation)
  std::int64_t updates = 0;
  bool stopped = false;  // ended early by the stop flag (a checkpoint was written)
  float last_validation_sr = -1;
};

using EnvironmentOpener =
    std::function<Expected<std::unique_ptr<EnvironmentInterface>>(const std::string& scene)>;
// Success rate (0..1) of the model in `checkpoint` on the caller's validation
// episodes; `update` names the run (the CLI runs eval's runner on a val slice).
using Validator =
    std::function<Expected<float>(const std::string& checkpoint, std::int64_t update)>;

// Trains into `out_dir` (created): checkpoint.pt, best.pt, log.csv, train.txt
// (this config, checked on resume). `scenes` are the training scenes, opened
// through `open`; `validate` (may be empty) is called every validate_every
// updates and at the end, and best.pt keeps the best. With `resume`, continues from
// out_dir/checkpoint.pt and refuses a checkpoint or train.txt that does not match `config`, naming
// what differs. `stop` (may be null) is polled between updates: a checkpoint is written and the
// result says stopped. `progress` (may be empty) gets every row.
Expected<TrainResult> train(const std::vector<std::string>& scenes, const std::string& out_dir,
                            const TrainConfig& config, bool resume, const EnvironmentOpener& open,
                            const Validator& validate, const std::atomic<bool>* stop,
                            const std::function<void(const TrainProgress&)>& progress);

// The shortest-path expert's action from `state` of `env` given the distances
// to the goal set (distances_to_goal): Done at a goal state, else the first action of
// kAllActions order whose successor is one step closer; -1 when unreachable.
int expert_action(const EnvironmentInterface& env, const std::vector<int>& distance, int state);

// The schedule of a TrainConfig as key=value lines (the keys of
// run_schedule_keys(), config.h), written after the model's text form into a
// run's config.txt; run_config_from_text() reads the model back from it.
std::string train_config_to_text(const TrainConfig& config);

}  // namespace datnav::dat
