#include "datnav/env/offline_export.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "datnav/nav/world.h"
#include "hand_room.h"
#include "test_files.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TEST(OfflineExport, KeysAreInTheAiThorFrame) {
  const ProtocolConfig p;
  // x is mirrored, rotation turns the other way, z and horizon stay.
  EXPECT_EQ(thor_state_key(testing::at(1.5f, 2.25f, 90, 30), p), "-1.50|2.25|270|30");
  EXPECT_EQ(thor_state_key(testing::at(0.0f, -0.5f, 0), p), "0.00|-0.50|0|0");  // never "-0.00"
  EXPECT_EQ(thor_state_key(testing::at(-0.25f, 0.0f, 315), p), "0.25|0.00|45|0");
  CachedObject o;
  o.category = "Pot";
  o.centre = {-0.62f, 0.85f, 1.4f};
  EXPECT_EQ(thor_object_id(o), "Pot|+00.62|+00.85|+01.40");
  o.centre = {10.123f, 0.004f, -1.47f};
  EXPECT_EQ(thor_object_id(o), "Pot|-10.12|+00.00|-01.47");
  EXPECT_EQ(thor_scene_name("kitchen", 5), "FloorPlan5");
  EXPECT_EQ(thor_scene_name("living_room", 22), "FloorPlan222");
  EXPECT_EQ(thor_scene_name("bedroom", 30), "FloorPlan330");
  EXPECT_EQ(thor_scene_name("bathroom", 1), "FloorPlan401");
  EXPECT_EQ(thor_scene_name("garage", 1), "");
  // Apartments: RoboTHOR's layout_furnishing names (5 furnishings a layout).
  EXPECT_EQ(thor_scene_name("apartment", 1), "FloorPlan_Train1_1");
  EXPECT_EQ(thor_scene_name("apartment", 7), "FloorPlan_Train2_2");
  EXPECT_EQ(thor_scene_name("apartment", 60), "FloorPlan_Train12_5");
  EXPECT_EQ(thor_scene_name("apartment", 61), "FloorPlan_Val1_1");
  EXPECT_EQ(thor_scene_name("apartment", 75), "FloorPlan_Val3_5");
  EXPECT_EQ(thor_scene_name("apartment", 76), "FloorPlan_Test1_1");
  EXPECT_EQ(thor_scene_name("apartment", 89), "FloorPlan_Test3_4");
  EXPECT_EQ(thor_scene_name("apartment", 90), "");
  EXPECT_EQ(thor_scene_name("apartment", 0), "");
  EXPECT_EQ(thor_scene_name("kitchen", 0), "");
}

// The original controller's move rule (rotation 45: x += g, z += g, ...) and
// rotation rule (RotateLeft -45, RotateRight +45) hold on the exported keys.
TEST(OfflineExport, GraphFollowsTheOriginalControllerRules) {
  const fs::path dir = testing::temp_folder();
  auto world = make_world(testing::make_hand_room());
  ASSERT_TRUE(world.ok());
  StateCacheConfig config;
  config.render_size = 0;
  ASSERT_TRUE(
      write_state_cache(**world, (dir / "c").string(), {"c", "bedroom", "test", 22}, config).ok());
  auto cache = read_state_cache((dir / "c").string());
  ASSERT_TRUE(cache.ok()) << cache.error().message;
  auto summary = export_offline_scene(*cache, (dir / "out").string());
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_EQ(summary->states, 213 * 16);
  EXPECT_FALSE(fs::exists(dir / "out" / "images.hdf5"));  // nothing rendered
  std::ifstream in(dir / "out" / "graph.json");
  const json graph = json::parse(in);
  EXPECT_EQ(graph["directed"], true);
  ASSERT_EQ(graph["nodes"].size(), 213u * 16u);
  std::set<std::pair<std::string, std::string>> edges;
  for (const json& l : graph["links"])
    edges.insert({l["source"].get<std::string>(), l["target"].get<std::string>()});
  // From (1.0, 1.0) facing yaw 0 (+z): thor key 1.0 -> x -1.00.
  const std::string from = "-1.00|1.00|0|0";
  EXPECT_TRUE(edges.count({from, "-1.00|1.25|0|0"}));    // MoveAhead along +z
  EXPECT_TRUE(edges.count({from, "-1.00|1.00|315|0"}));  // RotateLeft: rotation - 45
  EXPECT_TRUE(edges.count({from, "-1.00|1.00|45|0"}));   // RotateRight: rotation + 45
  EXPECT_TRUE(edges.count({from, "-1.00|1.00|0|30"}));   // LookDown
  EXPECT_FALSE(edges.count({from, from}));
  // Thor rotation 45 moves +x and +z in the thor frame.
  EXPECT_TRUE(edges.count({"-1.00|1.00|45|0", "-0.75|1.25|45|0"}));
  std::ifstream oa_in(dir / "out" / "optimal_action.json");
  const json optimal = json::parse(oa_in);
  ASSERT_TRUE(optimal.contains(from));
  EXPECT_TRUE(optimal[from].contains("Bowl"));
  EXPECT_GE(optimal[from]["Bowl"].get<int>(), 0);
  // Every category is listed; an absent one (no toaster here) says so.
  EXPECT_EQ(optimal[from].size(), std::size_t(kNumTargetCategories));
  EXPECT_EQ(optimal[from]["Toaster"].get<int>(), kOptimalActionAbsent);
  // DOA's and HOZ's name for the detection rows: only with them (nothing rendered here).
  EXPECT_FALSE(fs::exists(dir / "out" / kDetectionFeatureFile));
  EXPECT_FALSE(fs::exists(dir / "out" / kDetectionFeatureFileDoa));
}

}  // namespace
}  // namespace datnav
