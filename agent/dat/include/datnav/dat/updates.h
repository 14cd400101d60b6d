// Training updates of a DatModel (torch-free façade): imitation of the
// shortest-path expert (the paper's step-by-step pretraining of search
// thinking) and batched advantage actor-critic with GAE. Environments, expert
// and rollout collection live with the caller (`datnav train`).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "datnav/dat/model.h"

namespace datnav::dat {

// Proximal policy optimisation (clipped objective, GAE; Schulman et al. 2017,
// the objective of Habitat's DD-PPO).
struct PpoOptions {
  int epochs = 2;                    // passes over each rollout
  int minibatches = 2;               // per epoch, split by environment (whole sequences)
  float clip = 0.2f;                 // ratio clip epsilon
  bool normalise_advantages = true;  // per rollout: zero mean, unit deviation
};

struct TrainerOptions {
  float learning_rate = 1e-4f;  // Adam
  float gamma = 0.99f;
  float gae_lambda = 1.0f;  // the authors' tau
  float entropy_weight = 0.01f;
  float value_weight = 0.5f;
  float max_grad_norm = 100.0f;  // the authors' clip
  PpoOptions ppo;
};

// T steps of B agents collected with DatModel::step from the state saved by
// Trainer::begin_rollout().
struct Rollout {
  std::vector<std::vector<StepInput>> inputs;  // T x B
  std::vector<std::vector<int>> actions;       // T x B, 0..5
  std::vector<std::vector<float>> rewards;     // T x B
  std::vector<std::vector<bool>> done;         // T x B: the episode ended with this step
  std::vector<float> bootstrap_value;          // B: value of the state after step T (0 if done)
  // PPO only: the behaviour policy's log-probability of each action and its
  // value estimate at collection time (T x B).
  std::vector<std::vector<float>> log_probs;
  std::vector<std::vector<float>> values;
};

// Generalised advantage estimation over T x B steps: advantage[t][b] =
// sum_k (gamma lambda)^k delta[t+k][b] with delta = r + gamma V(next) - V,
// cut where done; returns = advantage + values. `bootstrap` is V after the
// last step (ignored where the last step is done).
struct Advantages {
  std::vector<std::vector<float>> advantage, returns;  // T x B
};
Advantages generalised_advantages(const std::vector<std::vector<float>>& rewards,
                                  const std::vector<std::vector<float>>& values,
                                  const std::vector<std::vector<bool>>& done,
                                  const std::vector<float>& bootstrap, float gamma, float lambda);

// The PPO loss terms of N samples, for tests and documentation (the update
// computes the same with gradients):
//   ratio = exp(new - old); policy = -mean(min(ratio A, clip(ratio, 1-e, 1+e) A));
//   value = 0.5 mean((returns - value)^2); clip_fraction = share with |ratio-1| > e.
struct PpoTerms {
  double policy_loss = 0, value_loss = 0, clip_fraction = 0;
};
PpoTerms ppo_terms(const std::vector<float>& new_log_prob, const std::vector<float>& old_log_prob,
                   const std::vector<float>& advantage, const std::vector<float>& value,
                   const std::vector<float>& returns, float clip);

struct UpdateStats {
  float loss = 0, policy_loss = 0, value_loss = 0, entropy = 0;
  float clip_fraction = 0;  // PPO: share of samples whose ratio was clipped (last epoch)
  float approx_kl = 0;      // PPO: mean(old - new log-probability) (last epoch)
};

// Keeps a pointer to the model: the model must outlive the trainer and not move.
class Trainer {
 public:
  Trainer(DatModel& model, const TrainerOptions& options);
  Trainer(Trainer&&) noexcept;
  ~Trainer();

  // Cross-entropy of the expert's actions for B independent (state, target)
  // samples, each from a zero LSTM state and an empty TOMG history (the paper's
  // step-by-step action prediction); one Adam step. Returns the loss before it.
  float imitation_update(const std::vector<StepInput>& inputs, const std::vector<int>& expert);

  // Saves the model's LSTM state as the start of the next rollout.
  void begin_rollout();
  // Recomputes the rollout with gradients from the saved state (zeroing an
  // agent's state after its episode ends), then one Adam step on
  // policy loss - entropy_weight * entropy + value_weight * value loss.
  UpdateStats actor_critic_update(const Rollout& rollout);
  // PPO on a rollout with log_probs and values (collected with dropout off,
  // set_training(false), so that the first epoch's ratio is 1): options.ppo.epochs
  // passes, each over options.ppo.minibatches groups of environments (whole
  // sequences from the saved state), one Adam step per group on
  // policy - entropy_weight * entropy + value_weight * value loss.
  UpdateStats ppo_update(const Rollout& rollout);

  // Training checkpoint: the model (DatModel::load reads it as a plain model
  // checkpoint), the Adam state, the update counter and LibTorch's CPU RNG state.
  Expected<bool> save(const std::string& path) const;
  // Restores the optimizer, counter and RNG from a checkpoint written by save()
  // whose model config equals this trainer's model (load the model itself with
  // DatModel::load first); a mismatch or a plain model checkpoint is refused.
  Expected<bool> resume(const std::string& path);
  std::int64_t updates() const;
  // Sets Adam's learning rate for the next updates (e.g. per training phase).
  void set_learning_rate(float learning_rate);

  struct Impl;

 private:
  DatModel* model_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace datnav::dat
