#include "datnav/agent/agent.h"

#include <gtest/gtest.h>

#include <array>

namespace datnav {
namespace {

TEST(Agent, FactoryKnowsItsAgents) {
  auto random = make_agent("random");
  ASSERT_TRUE(random.ok());
  EXPECT_EQ((*random)->name(), "random");
  EXPECT_FALSE((*random)->privileged());
  auto oracle = make_agent("oracle");
  ASSERT_TRUE(oracle.ok());
  EXPECT_TRUE((*oracle)->privileged());
  auto bad = make_agent("randm");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("expected random, oracle"), std::string::npos);
}

TEST(Agent, RandomIsDeterministicPerEpisodeAndUniform) {
  auto a = std::move(make_agent("random")).value();
  auto b = std::move(make_agent("random")).value();
  EpisodeSpec e1{"test_kitchen_0001", "k", "kitchen", 0, "AlarmClock", 7, "ai2thor"};
  EpisodeSpec e2 = e1;
  e2.episode_id = "test_kitchen_0002";
  Observation o;
  std::array<int, kNumActions> counts{};
  a->reset(e1);
  b->reset(e1);
  std::vector<Action> first;
  for (int i = 0; i < 60000; ++i) {
    const Action x = a->act(o);
    ASSERT_EQ(x, b->act(o)) << i;
    ++counts[static_cast<int>(x)];
    if (i < 50) first.push_back(x);
  }
  // Uniform over the 6 actions: each within 3% of 10000 (binomial sd ~ 91).
  for (int c : counts) EXPECT_NEAR(c, 10000, 300);
  // A different episode draws a different sequence; the same one repeats.
  a->reset(e2);
  std::vector<Action> other;
  for (int i = 0; i < 50; ++i) other.push_back(a->act(o));
  EXPECT_NE(first, other);
  a->reset(e1);
  for (int i = 0; i < 50; ++i) EXPECT_EQ(a->act(o), first[i]);
}

TEST(Agent, WalkNeverCallsDoneAndRepeatsPerEpisode) {
  auto a = std::move(make_agent("walk")).value();
  auto b = std::move(make_agent("walk")).value();
  EXPECT_EQ(a->name(), "walk");
  EXPECT_FALSE(a->privileged());
  EpisodeSpec e{"test_kitchen_0001", "k", "kitchen", 0, "AlarmClock", 7, "ai2thor"};
  a->reset(e);
  b->reset(e);
  Observation o;
  std::array<int, kNumActions> counts{};
  for (int i = 0; i < 50000; ++i) {
    const Action x = a->act(o);
    ASSERT_EQ(x, b->act(o)) << i;
    ++counts[static_cast<int>(x)];
  }
  // Never Done; the other 5 uniform, each within 3% of 10000 (binomial sd ~ 89).
  EXPECT_EQ(counts[static_cast<int>(Action::Done)], 0);
  for (Action x : kAllActions) {
    if (x != Action::Done) {
      EXPECT_NEAR(counts[static_cast<int>(x)], 10000, 300);
    }
  }
}

class FixedView : public PrivilegedView {
 public:
  Action best_action() const override { return Action::LookDown; }
};

TEST(Agent, OracleFollowsThePrivilegedView) {
  auto oracle = std::move(make_agent("oracle")).value();
  FixedView view;
  oracle->attach(&view);
  oracle->reset({});
  EXPECT_EQ(oracle->act(Observation{}), Action::LookDown);
  EXPECT_NE(keyed_random(1, "a", 0), keyed_random(1, "a", 1));
  EXPECT_NE(keyed_random(1, "a", 0), keyed_random(2, "a", 0));
  EXPECT_EQ(keyed_random(1, "a", 5), keyed_random(1, "a", 5));
}

Expected<std::unique_ptr<Agent>> make_test_agent(const std::string& argument) {
  if (argument != "ok") return make_error("test agent", "bad argument " + argument);
  return make_agent("random");
}

TEST(Agent, RegisteredFactoriesReceiveTheirArgument) {
  EXPECT_FALSE(make_agent("test:ok").ok());  // not registered yet
  register_agent_factory("test", make_test_agent);
  auto ok = make_agent("test:ok");
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ((*ok)->name(), "random");
  auto bad = make_agent("test:other");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("bad argument other"), std::string::npos);
}

}  // namespace
}  // namespace datnav
