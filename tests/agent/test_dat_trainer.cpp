#include "datnav/dat/trainer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include "../sim/test_files.h"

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

TEST(DatTrainer, ResumeContinuesExactly) {
  const auto dir = testing::temp_folder();
  const auto path = (dir / "train.pt").string();
  auto config = variant_config("cpu", "dat");
  const auto inputs = samples(*config, 6, 8);
  const std::vector<int> expert = {0, 1, 2, 3, 4, 5};
  auto model = DatModel::create(*config, 2);
  model->set_training(true);  // dropout on: the RNG state matters
  Trainer trainer(*model, {});
  for (int i = 0; i < 3; ++i) trainer.imitation_update(inputs, expert);
  ASSERT_TRUE(trainer.save(path).ok());
  std::vector<float> straight;
  for (int i = 0; i < 3; ++i) straight.push_back(trainer.imitation_update(inputs, expert));

  auto resumed_model = DatModel::load(path);  // a training checkpoint is also a model one
  ASSERT_TRUE(resumed_model.ok()) << resumed_model.error().message;
  resumed_model->set_training(true);
  Trainer resumed(*resumed_model, {});
  auto ok = resumed.resume(path);
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_EQ(resumed.updates(), 3);
  std::vector<float> again;
  for (int i = 0; i < 3; ++i) again.push_back(resumed.imitation_update(inputs, expert));
  EXPECT_EQ(straight, again);

  // Another model's trainer, and a plain model checkpoint, are refused.
  auto other = DatModel::create(*variant_config("cpu", "tamsa-a4"), 2);
  Trainer wrong(*other, {});
  auto refused = wrong.resume(path);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("circle_padding"), std::string::npos)
      << refused.error().message;
  const auto plain = (dir / "plain.pt").string();
  ASSERT_TRUE(model->save(plain).ok());
  EXPECT_FALSE(resumed.resume(plain).ok());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace datnav::dat
