#include "datnav/dat/trainer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace datnav::dat {
namespace {

std::vector<StepInput> samples(const DatConfig& c, int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<StepInput> out(n);
  for (int i = 0; i < n; ++i) {
    auto& in = out[i];
    in.image.resize(c.image_dim());
    for (auto& v : in.image) v = u(rng);
    in.objects.resize(kNumCategories * c.object_dim());
    for (auto& v : in.objects) v = u(rng);
    in.target = i % kNumCategories;
    in.tomg.assign(c.tomg_length * kEgoValues, 0.0f);
  }
  return out;
}

double probability(const StepOutput& out, int action) {
  double total = 0;
  for (float l : out.logits) total += std::exp(l);
  return std::exp(out.logits[action]) / total;
}

TEST(DatTrainer, ImitationLowersTheLoss) {
  auto config = variant_config("cpu", "dat");
  auto model = DatModel::create(*config, 1);
  ASSERT_TRUE(model.ok());
  model->set_training(true);
  TrainerOptions options;
  options.learning_rate = 1e-3f;
  Trainer trainer(*model, options);
  const auto inputs = samples(*config, 12, 2);
  std::vector<int> expert;
  for (const auto& in : inputs) expert.push_back(in.target % kNumActions);  // a rule of the target
  const float first = trainer.imitation_update(inputs, expert);
  EXPECT_NEAR(first, std::log(6.0f), 0.1f);  // the actor starts near uniform
  float last = first;
  for (int i = 0; i < 60; ++i) last = trainer.imitation_update(inputs, expert);
  EXPECT_LT(last, 0.5f * first);
}

TEST(DatTrainer, ActorCriticLearnsARewardedAction) {
  auto config = variant_config("cpu", "dat");
  auto model = DatModel::create(*config, 4);
  ASSERT_TRUE(model.ok());
  TrainerOptions options;
  options.learning_rate = 1e-3f;
  Trainer trainer(*model, options);
  const int agents = 4, steps = 5;
  const auto inputs = samples(*config, agents, 3);
  std::mt19937 rng(5);
  model->reset(agents);
  const double before = probability(model->step(inputs)[0], 0);
  for (int update = 0; update < 40; ++update) {
    model->reset(agents);
    trainer.begin_rollout();
    Rollout r;
    for (int t = 0; t < steps; ++t) {
      const auto out = model->step(inputs);
      std::vector<int> actions;
      std::vector<float> rewards;
      for (const auto& o : out) {
        std::vector<double> p(kNumActions);
        for (int a = 0; a < kNumActions; ++a) p[a] = probability(o, a);
        const int a = std::discrete_distribution<int>(p.begin(), p.end())(rng);
        actions.push_back(a);
        rewards.push_back(a == 0 ? 1.0f : 0.0f);  // MoveAhead pays
      }
      r.inputs.push_back(inputs);
      r.actions.push_back(actions);
      r.rewards.push_back(rewards);
      r.done.push_back(std::vector<bool>(agents, t == steps - 1));
    }
    r.bootstrap_value.assign(agents, 0.0f);
    const auto stats = trainer.actor_critic_update(r);
    EXPECT_TRUE(std::isfinite(stats.loss));
    EXPECT_GT(stats.entropy, 0.0f);
  }
  model->reset(agents);
  const double after = probability(model->step(inputs)[0], 0);
  EXPECT_GT(after, before + 0.2) << before << " -> " << after;
}

}  // namespace
}  // namespace datnav::dat
