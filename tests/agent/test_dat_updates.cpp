#include "datnav/dat/updates.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include "test_files.h"

namespace datnav::dat {
namespace {

// Rows of the default (ai2thor) target set, which these models use.
constexpr int kCategories22 = 22;

std::vector<StepInput> samples(const DatConfig& c, int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<StepInput> out(n);
  for (int i = 0; i < n; ++i) {
    auto& in = out[i];
    in.image.resize(c.image_dim());
    for (auto& v : in.image) v = u(rng);
    in.objects.resize(kCategories22 * c.object_dim());
    for (auto& v : in.objects) v = u(rng);
    in.target = i % kCategories22;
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

// GAE by hand: 2 steps, 2 agents, gamma 0.5, lambda 0.5.
//   agent 0: r = (1, 2), V = (0.5, 1.0), not done, bootstrap 4.
//     delta1 = 2 + 0.5 * 4 - 1.0 = 3;  A1 = 3
//     delta0 = 1 + 0.5 * 1.0 - 0.5 = 1;  A0 = 1 + 0.25 * 3 = 1.75
//   agent 1: r = (1, 0), V = (0, 2), done after step 0, bootstrap 10 (used at step 1).
//     delta1 = 0 + 0.5 * 10 - 2 = 3;  A1 = 3
//     delta0 = 1 + 0 - 0 = 1 (cut);  A0 = 1
TEST(DatTrainer, GeneralisedAdvantagesByHand) {
  const auto a = generalised_advantages({{1, 1}, {2, 0}}, {{0.5f, 0}, {1.0f, 2}},
                                        {{false, true}, {false, false}}, {4, 10}, 0.5f, 0.5f);
  ASSERT_EQ(a.advantage.size(), 2u);
  EXPECT_FLOAT_EQ(a.advantage[1][0], 3.0f);
  EXPECT_FLOAT_EQ(a.advantage[0][0], 1.75f);
  EXPECT_FLOAT_EQ(a.advantage[1][1], 3.0f);
  EXPECT_FLOAT_EQ(a.advantage[0][1], 1.0f);
  EXPECT_FLOAT_EQ(a.returns[0][0], 2.25f);
  EXPECT_FLOAT_EQ(a.returns[1][1], 5.0f);
  // lambda 1, gamma 1 and no ends: the advantage is the return to go minus V.
  const auto mc = generalised_advantages({{1}, {1}, {1}}, {{0}, {0}, {0}},
                                         {{false}, {false}, {false}}, {2}, 1.0f, 1.0f);
  EXPECT_FLOAT_EQ(mc.advantage[0][0], 5.0f);
  EXPECT_FLOAT_EQ(mc.advantage[2][0], 3.0f);
}

// The clipped objective by hand, clip 0.2, four samples:
//   ratio e^0 = 1, A = 2:            min(2, 2) = 2
//   ratio e^ln1.5 = 1.5, A = 1:      min(1.5, 1.2) = 1.2   (clipped)
//   ratio e^ln0.5 = 0.5, A = -1:     min(-0.5, -0.8) = -0.8 (clipped)
//   ratio e^ln1.1 = 1.1, A = -3:     min(-3.3, -3.3) = -3.3
//   policy loss = -(2 + 1.2 - 0.8 - 3.3) / 4 = 0.225; clipped share 2/4.
//   value loss = 0.5 * mean((1-0)^2, (0-2)^2, (3-3)^2, (-1-1)^2) = 0.5 * 9/4 = 1.125.
TEST(DatTrainer, PpoTermsByHand) {
  const std::vector<float> old_lp = {-1.0f, -2.0f, -0.5f, -1.5f};
  std::vector<float> new_lp = {-1.0f, -2.0f + std::log(1.5f), -0.5f + std::log(0.5f),
                               -1.5f + std::log(1.1f)};
  const auto t = ppo_terms(new_lp, old_lp, {2, 1, -1, -3}, {0, 2, 3, 1}, {1, 0, 3, -1}, 0.2f);
  EXPECT_NEAR(t.policy_loss, 0.225, 1e-6);
  EXPECT_NEAR(t.value_loss, 1.125, 1e-6);
  EXPECT_NEAR(t.clip_fraction, 0.5, 1e-9);
}

// PPO on the bandit of ActorCriticLearnsARewardedAction: a first epoch on
// data from the current policy has ratio 1 (KL 0), and the rewarded action's
// probability rises.
TEST(DatTrainer, PpoLearnsARewardedAction) {
  auto config = variant_config("cpu", "ablation-1");
  auto model = DatModel::create(*config, 4);
  ASSERT_TRUE(model.ok());
  model->set_training(false);
  TrainerOptions options;
  options.learning_rate = 1e-3f;
  options.ppo.epochs = 1;
  options.ppo.minibatches = 1;
  Trainer trainer(*model, options);
  const int agents = 4, steps = 5;
  const auto inputs = samples(*config, agents, 3);
  std::mt19937 rng(5);
  model->reset(agents);
  const double before = probability(model->step(inputs)[0], 0);
  for (int update = 0; update < 30; ++update) {
    model->reset(agents);
    trainer.begin_rollout();
    Rollout r;
    for (int t = 0; t < steps; ++t) {
      const auto out = model->step(inputs);
      std::vector<int> actions;
      std::vector<float> rewards, log_probs, values;
      for (const auto& o : out) {
        std::vector<double> p(kNumActions);
        for (int a = 0; a < kNumActions; ++a) p[a] = probability(o, a);
        const int a = std::discrete_distribution<int>(p.begin(), p.end())(rng);
        actions.push_back(a);
        rewards.push_back(a == 0 ? 1.0f : 0.0f);
        log_probs.push_back(static_cast<float>(std::log(p[a])));
        values.push_back(o.value);
      }
      r.inputs.push_back(inputs);
      r.actions.push_back(actions);
      r.rewards.push_back(rewards);
      r.log_probs.push_back(log_probs);
      r.values.push_back(values);
      r.done.push_back(std::vector<bool>(agents, t == steps - 1));
    }
    r.bootstrap_value.assign(agents, 0.0f);
    const auto stats = trainer.ppo_update(r);
    EXPECT_TRUE(std::isfinite(stats.loss));
    EXPECT_NEAR(stats.approx_kl, 0.0f, 1e-4f);  // one epoch: the data's own policy
    EXPECT_FLOAT_EQ(stats.clip_fraction, 0.0f);
  }
  EXPECT_EQ(trainer.updates(), 30);
  model->reset(agents);
  const double after = probability(model->step(inputs)[0], 0);
  EXPECT_GT(after, before + 0.2) << before << " -> " << after;
}

}  // namespace
}  // namespace datnav::dat
