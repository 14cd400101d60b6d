#include "datnav/env/cached_environment.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "datnav/base/random.h"
#include "datnav/env/planning.h"
#include "datnav/nav/world.h"
#include "hand_room.h"
#include "test_files.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;

constexpr int kSize = 48;

EnvironmentConfig noisy_config(bool render) {
  EnvironmentConfig c;
  c.render = render;
  c.render_config.set_image_size(kSize);
  c.render_config.egl.device = "cpu";
  // Every kind of detector noise, so the seeded re-application is exercised.
  c.detector.box_jitter = 0.1f;
  c.detector.confidence_noise = 0.1f;
  c.detector.miss_rate = 0.2f;
  c.detector.false_positive_rate = 0.1f;
  c.detector.min_pixels = 3;
  c.detector.area_scale = 0.004f;
  c.detector.seed = 11;
  return c;
}

class CachedEnvironmentTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("datnav_CachedEnvironmentTest_" + std::to_string(getpid())));
    fs::remove_all(*dir_);
    auto world = make_world(testing::make_hand_room());
    ASSERT_TRUE(world.ok()) << world.error().message;
    StateCacheConfig config;
    config.render_size = kSize;
    config.egl.device = "cpu";
    auto written = write_state_cache(**world, (*dir_ / "hand_room").string(),
                                     {"hand_room", "bedroom", "test", 22}, config);
    ASSERT_TRUE(written.ok()) << written.error().message;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static std::string cache_dir() { return (*dir_ / "hand_room").string(); }
  static std::unique_ptr<EnvironmentInterface> live(const EnvironmentConfig& config) {
    auto world = make_world(testing::make_hand_room());
    auto env = Environment::create(std::move(world).value(), config);
    EXPECT_TRUE(env.ok()) << env.error().message;
    return std::make_unique<Environment>(std::move(env).value());
  }
  static std::unique_ptr<EnvironmentInterface> cached(const EnvironmentConfig& config) {
    auto env = open_cached_environment(cache_dir(), config);
    EXPECT_TRUE(env.ok()) << env.error().message;
    return std::move(env).value();
  }
  static fs::path* dir_;
};
fs::path* CachedEnvironmentTest::dir_ = nullptr;

void expect_same(const Observation& a, const Observation& b, const std::string& where) {
  ASSERT_EQ(a.step, b.step) << where;
  ASSERT_EQ(a.width, b.width) << where;
  ASSERT_EQ(a.height, b.height) << where;
  ASSERT_EQ(a.rgb == nullptr, b.rgb == nullptr) << where;
  if (a.rgb) {
    ASSERT_EQ(*a.rgb, *b.rgb) << where;
  }
  ASSERT_EQ(a.depth, nullptr);
  ASSERT_EQ(b.depth, nullptr);
  ASSERT_EQ(a.pose.x, b.pose.x) << where;
  ASSERT_EQ(a.pose.z, b.pose.z) << where;
  ASSERT_EQ(a.pose.rotation, b.pose.rotation) << where;
  ASSERT_EQ(a.pose.horizon, b.pose.horizon) << where;
  ASSERT_EQ(a.last_action_success, b.last_action_success) << where;
  ASSERT_EQ(a.target, b.target) << where;
  ASSERT_EQ(a.target_name, b.target_name) << where;
  for (int c = 0; c < kNumTargetCategories; ++c) {
    const Detection& x = a.detections[c];
    const Detection& y = b.detections[c];
    ASSERT_EQ(x.present, y.present) << where << " category " << c;
    ASSERT_EQ(x.confidence, y.confidence) << where << " category " << c;
    ASSERT_EQ(x.box, y.box) << where << " category " << c;
    ASSERT_EQ(x.object, y.object) << where << " category " << c;
    ASSERT_EQ(x.pixels, y.pixels) << where << " category " << c;
  }
}

void expect_same(const StepTruth& a, const StepTruth& b, const std::string& where) {
  ASSERT_EQ(a.target_visible, b.target_visible) << where;
  ASSERT_EQ(a.detector_sees, b.detector_sees) << where;
  ASSERT_EQ(a.collided, b.collided) << where;
  ASSERT_EQ(a.success_action, b.success_action) << where;
  ASSERT_EQ(a.done, b.done) << where;
}

// Random walks from spread-out starts towards both targets, live against cached.
void compare_walks(EnvironmentInterface& live, EnvironmentInterface& cached, int episodes,
                   int steps, int* detector_hits, int* collisions) {
  ASSERT_EQ(live.state_count(), cached.state_count());
  for (int e = 0; e < episodes; ++e) {
    const int start = int(splitmix64(1000 + e) % std::uint64_t(live.state_count()));
    const int target = *target_category_index(e % 2 ? "Bowl" : "GarbageCan");
    const AgentPose pose = live.state_pose(start);
    const std::string where = "episode " + std::to_string(e);
    expect_same(live.reset(pose, target, 77 + e), cached.reset(pose, target, 77 + e), where);
    expect_same(live.truth(), cached.truth(), where);
    for (int t = 0; t < steps; ++t) {
      // MoveAhead twice as often as the others, so walks cover the room.
      const int draw = int(splitmix64(e * 1000003ull + t) % 6);
      const Action a = draw == 5 ? Action::MoveAhead : static_cast<Action>(draw);
      const std::string at = where + " step " + std::to_string(t);
      expect_same(live.step(a), cached.step(a), at);
      expect_same(live.truth(), cached.truth(), at);
      ASSERT_EQ(live.pose(), cached.pose()) << at;
      ASSERT_EQ(live.state(), cached.state()) << at;
      *detector_hits += live.truth().detector_sees;
      *collisions += live.truth().collided;
    }
  }
}

TEST_F(CachedEnvironmentTest, RenderedStepsAreIdenticalToTheLiveOnes) {
  const EnvironmentConfig config = noisy_config(true);
  auto a = live(config);
  auto b = cached(config);
  int hits = 0, collisions = 0;
  compare_walks(*a, *b, 12, 40, &hits, &collisions);
  EXPECT_GT(hits, 0);  // the detector really saw targets on the way
  EXPECT_GT(collisions, 0);
}

TEST_F(CachedEnvironmentTest, BlindStepsAreIdenticalToTheLiveOnes) {
  const EnvironmentConfig config = noisy_config(false);
  auto a = live(config);
  auto b = cached(config);
  int hits = 0, collisions = 0;
  compare_walks(*a, *b, 40, 60, &hits, &collisions);
  EXPECT_EQ(hits, 0);
  EXPECT_GT(collisions, 0);
  EXPECT_EQ(b->scene_name(), "hand_room");
  EXPECT_EQ(b->room_type(), "bedroom");
  EXPECT_EQ(a->room_type(), "bedroom");
}

TEST_F(CachedEnvironmentTest, GoalsAndDistancesMatchTheLiveWorld) {
  auto a = live(noisy_config(false));
  auto b = cached(noisy_config(false));
  auto world = make_world(testing::make_hand_room());
  for (const char* category : {"Bowl", "GarbageCan", "Shelf", "Toaster"}) {
    const auto& goal = b->goal_states(category);
    EXPECT_EQ(goal, a->goal_states(category)) << category;
    EXPECT_EQ(&goal, &b->goal_states(category));  // computed once
    // The interface's BFS against NavGraph's own (an independent implementation).
    EXPECT_EQ(distances_to_goal(*b, goal), distances_to_goal((*world)->graph, goal)) << category;
  }
}

TEST_F(CachedEnvironmentTest, RefusesWhatItCannotServe) {
  EnvironmentConfig config = noisy_config(true);
  config.render_config.set_image_size(64);
  auto size = open_cached_environment(cache_dir(), config);
  ASSERT_FALSE(size.ok());
  EXPECT_NE(size.error().message.find("48 x 48"), std::string::npos) << size.error().message;
  config = noisy_config(true);
  config.depth = true;
  EXPECT_FALSE(open_cached_environment(cache_dir(), config).ok());
  config = noisy_config(true);
  config.instance_to_agent = true;
  EXPECT_FALSE(open_cached_environment(cache_dir(), config).ok());
  auto missing = open_cached_environment(cache_dir() + "_nope", noisy_config(false));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("_nope"), std::string::npos);
}

}  // namespace
}  // namespace datnav
