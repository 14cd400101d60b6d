#include "datnav/nav/world.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <thread>
#include <vector>

#include "hand_room.h"
#include "test_files.h"

namespace datnav {
namespace {

class WorldTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto world = make_world(testing::make_hand_room());
    ASSERT_TRUE(world.ok());
    world_ = std::move(world).value();
  }
  std::unique_ptr<World> world_;
};

TEST_F(WorldTest, Summary) {
  const SceneSummary s = summarize(*world_);
  EXPECT_EQ(s.positions, 213);
  EXPECT_EQ(s.states, 213 * 16);
  EXPECT_EQ(s.objects, 3);
  EXPECT_EQ(s.triangles, 96u);
  ASSERT_EQ(s.categories.size(), 3u);
  EXPECT_EQ(s.categories[0].category, "Bowl");
  EXPECT_TRUE(s.categories[0].is_target);
  EXPECT_GT(s.categories[0].states_seeing, 0);
  EXPECT_FALSE(s.categories[2].is_target);  // Shelf
  // A bedroom lacks 7 of its 8 targets here (only GarbageCan is present).
  EXPECT_EQ(s.missing_targets.size(), 7u);
}

// An apartment misses every one of the 22 targets it lacks (its rooms' union),
// here all but Bowl and GarbageCan.
TEST(World, AnApartmentListsTheTargetsOfItsRobothorSet) {
  Scene scene = testing::make_hand_room();
  scene.room_type = "apartment";
  auto world = make_world(std::move(scene));
  ASSERT_TRUE(world.ok()) << world.error().message;
  const SceneSummary s = summarize(**world);
  EXPECT_EQ(s.target_set, "robothor");
  EXPECT_EQ(s.target_count, 13);
  // RoboTHOR's 13 less the room's Bowl and GarbageCan.
  EXPECT_EQ(s.missing_targets.size(), 11u);
  EXPECT_EQ(std::count(s.missing_targets.begin(), s.missing_targets.end(), "Bowl"), 0);
  EXPECT_EQ(std::count(s.missing_targets.begin(), s.missing_targets.end(), "Apple"), 1);
  EXPECT_EQ(std::count(s.missing_targets.begin(), s.missing_targets.end(), "Toaster"), 0);
  // Only the set's categories count as targets: the shelf is none.
  for (const auto& c : s.categories) EXPECT_EQ(c.is_target, c.category != "Shelf") << c.category;
}

// The map frames the reachable floor widened by the 0.2 m body radius (grid
// centres 0.25 .. 3.75 -> 0.05 .. 3.95) and the objects, not a backdrop wall
// 2 m outside the room (which the scene's bounds include).
TEST(World, MapRegionIsTheReachableFloorAndTheObjectsNotAFarBackdrop) {
  Scene scene = testing::make_hand_room();
  ArchitecturePiece backdrop;
  scene.models.push_back(make_box_model({0.1f, 2.5f, 4.0f}, {6.05f, 1.25f, 2.0f}, 0));
  backdrop.model = static_cast<int>(scene.models.size()) - 1;
  scene.architecture.push_back(backdrop);
  scene.compute_bounds();
  auto world = make_world(std::move(scene));
  ASSERT_TRUE(world.ok()) << world.error().message;
  EXPECT_GE((*world)->scene->bounds.max().x(), 6.09f);
  const Eigen::AlignedBox2f box = map_region(**world);
  EXPECT_NEAR(box.min().x(), 0.05f, 1e-5f);
  EXPECT_NEAR(box.min().y(), 0.05f, 1e-5f);
  EXPECT_NEAR(box.max().x(), 3.95f, 1e-5f);
  EXPECT_NEAR(box.max().y(), 3.95f, 1e-5f);
}

TEST_F(WorldTest, ParsePose) {
  auto ok = parse_pose(*world_, "1.0,1.25,315,30");
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_EQ(ok->ix, 4);
  EXPECT_EQ(ok->iz, 5);
  EXPECT_EQ(ok->rotation, 315);
  EXPECT_EQ(ok->horizon, 30);
  EXPECT_EQ(parse_pose(*world_, "1,1,-45,0")->rotation, 315);
  for (const char* bad : {"1,1,0", "a,b,c,d", "1.1,1,0,0", "1,1,30,0", "1,1,0,15", "1,1,0,60",
                          "2,2,0,0", "1,1,0,0,0", "9,9,0,0"}) {
    EXPECT_FALSE(parse_pose(*world_, bad).ok()) << bad;
  }
  EXPECT_NE(parse_pose(*world_, "2,2,0,0").error().message.find("not a reachable grid position"),
            std::string::npos);
}

TEST_F(WorldTest, PathToCategory) {
  auto start = parse_pose(*world_, "2.0,1.25,180,0");
  ASSERT_TRUE(start.ok());
  auto path = path_to_category(*world_, *start, "Bowl");
  ASSERT_TRUE(path.ok()) << path.error().message;
  // Facing away: four rotations turn it round (the bowl is visible from
  // (2, 1.25) facing +z), unless a cheaper state sees it; never more than 5.
  EXPECT_LE(path->optimal_actions, 5);
  EXPECT_GE(path->optimal_actions, 2);
  EXPECT_TRUE(
      world_->visibility.is_visible(world_->physics, world_->graph.pose(path->goal_state), 1));
  auto unknown = path_to_category(*world_, *start, "Toastr");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("did you mean \"Toaster\""), std::string::npos);
  auto absent = path_to_category(*world_, *start, "Fridge");
  ASSERT_FALSE(absent.ok());
  EXPECT_NE(absent.error().message.find("no object of category"), std::string::npos);
}

// Habitat's simple_room.glb is z-up: the share's options must reach the World.
WorldOptions z_up() {
  WorldOptions options;
  options.load.up = UpAxis::Z;
  return options;
}

TEST(WorldShare, OneWorldPerPathWhileHeldThenFreed) {
  WorldShare share(z_up());
  const std::string path = testing::shared_asset("simple_room.glb");
  auto a = share.open(path);
  ASSERT_TRUE(a.ok()) << a.error().message;
  auto b = share.open(path);
  ASSERT_TRUE(b.ok()) << b.error().message;
  std::shared_ptr<const World> first = std::move(a).value();
  std::shared_ptr<const World> second = std::move(b).value();
  EXPECT_EQ(first.get(), second.get());
  EXPECT_EQ(share.open_count(), 1);
  // The same World open_world() builds with those options.
  auto direct = open_world(path, z_up());
  ASSERT_TRUE(direct.ok()) << direct.error().message;
  EXPECT_EQ(summarize(*first).states, summarize(**direct).states);
  EXPECT_EQ(summarize(*first).triangles, summarize(**direct).triangles);
  EXPECT_GT(summarize(*first).states, 0);
  // Released by everyone: freed, and opened afresh when asked again.
  const std::weak_ptr<const World> weak = first;
  first.reset();
  EXPECT_FALSE(weak.expired());  // `second` still holds it
  second.reset();
  EXPECT_TRUE(weak.expired());
  EXPECT_EQ(share.open_count(), 0);
  auto again = share.open(path);
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(share.open_count(), 1);
}

TEST(WorldShare, AMissingSceneIsAnErrorNamingItThatIsNotKept) {
  WorldShare share;
  auto missing = share.open("/nonexistent/datnav/room.glb");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("/nonexistent/datnav/room.glb"), std::string::npos)
      << missing.error().message;
  EXPECT_EQ(share.open_count(), 0);
  EXPECT_FALSE(share.open("/nonexistent/datnav/room.glb").ok());  // tried again, still missing
}

TEST(WorldShare, EntriesOfFreedOrFailedWorldsGoAtTheNextOpen) {
  WorldShare share(z_up());
  for (int i = 0; i < 5; ++i)
    EXPECT_FALSE(share.open("/nonexistent/datnav/room_" + std::to_string(i) + ".glb").ok());
  EXPECT_EQ(share.tracked_paths(), 1u);  // only the last failure, until the next open
  auto held = share.open(testing::shared_asset("simple_room.glb"));
  ASSERT_TRUE(held.ok()) << held.error().message;
  EXPECT_EQ(share.tracked_paths(), 1u);
  EXPECT_FALSE(share.open("/nonexistent/datnav/other.glb").ok());
  EXPECT_EQ(share.tracked_paths(), 2u);  // the held World stays
  const std::weak_ptr<const World> weak = *held;
  held = make_error("test", "released");
  EXPECT_TRUE(weak.expired());
  EXPECT_FALSE(share.open("/nonexistent/datnav/third.glb").ok());
  EXPECT_EQ(share.tracked_paths(), 1u);
  EXPECT_EQ(share.open_count(), 0);
}

TEST(WorldShare, ThreadsOpeningOnePathAtOnceGetOneWorld) {
  WorldShare share(z_up());
  const std::string path = testing::shared_asset("simple_room.glb");
  std::vector<std::shared_ptr<const World>> got(6);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < got.size(); ++i) {
    threads.emplace_back([&, i] {
      auto w = share.open(path);
      if (w.ok()) got[i] = std::move(w).value();
    });
  }
  for (auto& t : threads) t.join();
  for (const auto& w : got) {
    ASSERT_NE(w, nullptr);
    EXPECT_EQ(w.get(), got[0].get());
  }
  EXPECT_EQ(share.open_count(), 1);
}

}  // namespace
}  // namespace datnav
