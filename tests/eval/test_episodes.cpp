#include "datnav/eval/episodes.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <fstream>
#include <map>
#include <set>

#include "datnav/base/categories.h"
#include "datnav/nav/world.h"
#include "eval_fixture.h"
#include "test_files.h"

namespace datnav {
namespace {

class Episodes : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::temp_folder();
    scenes_ = testing::write_scene_set(dir_);
    ASSERT_FALSE(scenes_.empty());
    auto found = discover_scenes(scenes_);
    ASSERT_TRUE(found.ok()) << found.error().message;
    entries_ = *found;
  }
  std::string gz(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    gzFile f = gzopen(path.c_str(), "wb");
    gzwrite(f, text.data(), static_cast<unsigned>(text.size()));
    gzclose(f);
    return path;
  }
  std::filesystem::path dir_;
  std::string scenes_;
  std::vector<SceneEntry> entries_;
};

TEST_F(Episodes, SplitsFollowDesign) {
  EXPECT_EQ(split_of_floorplan(1), "train");
  EXPECT_EQ(split_of_floorplan(20), "train");
  EXPECT_EQ(split_of_floorplan(21), "val");
  EXPECT_EQ(split_of_floorplan(22), "test");
  EXPECT_EQ(split_of_floorplan(30), "test");
  EXPECT_EQ(split_of_floorplan(31), "unknown");
  ASSERT_EQ(entries_.size(), 3u);
  EXPECT_EQ(entries_[0].scene_id, "living_room_05");
  EXPECT_EQ(entries_[0].split, "train");
  EXPECT_EQ(entries_[1].split, "test");
  EXPECT_EQ(entries_[1].room_type, "living_room");
}

TEST_F(Episodes, GeneratedEpisodesAreValidAndDeterministic) {
  EpisodeGenConfig config;
  config.per_type = 30;
  config.seed = 3;
  auto episodes = generate_episodes(entries_, config);
  ASSERT_TRUE(episodes.ok()) << episodes.error().message;
  ASSERT_EQ(episodes->size(), 30u);  // only living rooms exist
  std::map<std::string, std::unique_ptr<World>> worlds;
  std::set<int> rotations, horizons;
  for (const auto& e : *episodes) {
    EXPECT_NE(e.scene_id, "living_room_05") << "a train scene in the test split";
    auto& w = worlds[e.scene_id];
    if (!w) w = std::move(open_world(scenes_ + "/" + e.scene_id)).value();
    const int s = w->graph.state_of(e.start);
    ASSERT_GE(s, 0);
    // L* recomputed by an independent BFS from the stored start.
    const auto goal = w->visibility.states_seeing(w->physics, w->graph, e.object_category);
    EXPECT_EQ(goal[s], 0) << "target visible from the start";
    const PathResult p = shortest_path(w->graph, s, goal);
    EXPECT_EQ(p.optimal_actions, e.optimal_actions);
    EXPECT_NEAR(p.length_m, e.geodesic_distance, 1e-9);
    EXPECT_GE(e.optimal_actions, 2);
    rotations.insert(e.start.rotation);
    horizons.insert(e.start.horizon);
  }
  EXPECT_GE(rotations.size(), 6u);
  EXPECT_EQ(horizons.size(), 2u);
  auto again = generate_episodes(entries_, config);
  ASSERT_TRUE(again.ok());
  auto a = write_episodes(*episodes, (dir_ / "a.json.gz").string(), config);
  auto b = write_episodes(*again, (dir_ / "b.json.gz").string(), config);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(*read_maybe_gzip(*a), *read_maybe_gzip(*b));
  // Round trip.
  auto back = read_episodes(*a);
  ASSERT_TRUE(back.ok()) << back.error().message;
  ASSERT_EQ(back->size(), episodes->size());
  EXPECT_TRUE(validate_against(*back, entries_, ProtocolConfig{}, *a).ok());
  for (std::size_t i = 0; i < back->size(); ++i) {
    EXPECT_EQ((*back)[i].episode_id, (*episodes)[i].episode_id);
    EXPECT_EQ((*back)[i].start, (*episodes)[i].start);
    EXPECT_EQ((*back)[i].optimal_actions, (*episodes)[i].optimal_actions);
  }
  config.seed = 4;
  auto other = generate_episodes(entries_, config);
  ASSERT_TRUE(other.ok());
  bool differs = false;
  for (std::size_t i = 0; i < other->size(); ++i)
    differs |= !((*other)[i].start == (*episodes)[i].start);
  EXPECT_TRUE(differs);
}

TEST_F(Episodes, ApartmentsGetEpisodesOfTheirOwnSplit) {
  // Two "apartments" (the test room relabelled; generated apartments are
  // checked in the scenes and CLI tests): floorplan 80 is a test apartment,
  // 10 a train one, by their metadata as gen-scenes writes it.
  Scene room = scenes::make_primitive_room(scenes::PrimitiveRoomConfig{});
  room.room_type = "apartment";
  for (const auto& [floorplan, split] : {std::pair{80, "test"}, std::pair{10, "train"}}) {
    scenes::SceneFolderExtras extras;
    extras.metadata_json = R"({"room_type": "apartment", "floorplan": )" +
                           std::to_string(floorplan) + R"(, "split": ")" + split + "\"}";
    ASSERT_TRUE(scenes::write_scene_folder(
                    room, scenes_ + "/apartment_" + std::to_string(floorplan), extras)
                    .ok());
  }
  auto found = discover_scenes(scenes_);
  ASSERT_TRUE(found.ok()) << found.error().message;
  ASSERT_EQ(found->size(), 5u);
  EXPECT_EQ((*found)[0].scene_id, "apartment_10");
  EXPECT_EQ((*found)[0].room_type, "apartment");
  EXPECT_EQ((*found)[0].split, "train");
  EXPECT_EQ((*found)[1].floorplan, 80);
  EXPECT_EQ((*found)[1].split, "test");
  EpisodeGenConfig config;
  config.per_type = 12;
  config.seed = 3;
  for (const std::string split : {"test", "train"}) {
    config.split = split;
    auto with = generate_episodes(*found, config);
    ASSERT_TRUE(with.ok()) << with.error().message;
    ASSERT_EQ(with->size(), 24u) << "12 living-room and 12 apartment episodes";
    // The living rooms' episodes come first and are those of a library
    // without apartments.
    auto without = generate_episodes(entries_, config);
    ASSERT_TRUE(without.ok());
    ASSERT_EQ(without->size(), 12u);
    for (std::size_t i = 0; i < 12; ++i) {
      EXPECT_EQ((*with)[i].episode_id, (*without)[i].episode_id);
      EXPECT_EQ((*with)[i].scene_id, (*without)[i].scene_id);
      EXPECT_EQ((*with)[i].start, (*without)[i].start);
      EXPECT_EQ((*with)[i].object_category, (*without)[i].object_category);
    }
    auto world = open_world(scenes_ + (split == "test" ? "/apartment_80" : "/apartment_10"));
    ASSERT_TRUE(world.ok()) << world.error().message;
    for (std::size_t i = 12; i < with->size(); ++i) {
      const Episode& e = (*with)[i];
      char id[64];
      std::snprintf(id, sizeof id, "%s_apartment_%04d", split.c_str(), int(i - 12));
      EXPECT_EQ(e.episode_id, id);
      EXPECT_EQ(e.room_type, "apartment");
      EXPECT_EQ(e.scene_id, split == "test" ? "apartment_80" : "apartment_10");
      EXPECT_TRUE(target_category_index(e.object_category).has_value());
      const int s = (*world)->graph.state_of(e.start);
      ASSERT_GE(s, 0) << e.episode_id;
      const auto goal =
          (*world)->visibility.states_seeing((*world)->physics, (*world)->graph, e.object_category);
      EXPECT_EQ(shortest_path((*world)->graph, s, goal).optimal_actions, e.optimal_actions);
    }
  }
  // Val: no living room nor apartment there.
  config.split = "val";
  EXPECT_FALSE(generate_episodes(*found, config).ok());
}

TEST_F(Episodes, BadFilesNameTheEpisode) {
  const std::string good_episode =
      R"({"episode_id": "e1", "scene_id": "living_room_22", "object_category": "Television",
          "start_pose": {"x": 3.0, "z": 1.5, "rotation": 0, "horizon": 0}, "info": {"optimal_actions": 5}})";
  struct Case {
    const char* name;
    std::string text;
    const char* expected;
  };
  const std::vector<Case> cases = {
      {"malformed", "{\"episodes\": [", "malformed JSON"},
      {"unknown category",
       R"({"episodes": [{"episode_id": "e1", "scene_id": "living_room_22", "object_category": "Tv",
          "start_pose": {"x": 3.0, "z": 1.5, "rotation": 0, "horizon": 0}, "info": {"optimal_actions": 5}}]})",
       "episode \"e1\": unknown target category \"Tv\""},
      {"missing field", R"({"episodes": [{"episode_id": "e2", "scene_id": "x"}]})",
       "episode \"e2\""},
      {"duplicate", "{\"episodes\": [" + good_episode + "," + good_episode + "]}",
       "duplicate episode_id"},
      {"empty", R"({"episodes": []})", "holds no episodes"},
      {"number overflow",
       R"({"episodes": [{"episode_id": "e1", "scene_id": "living_room_22", "object_category": "Tv",
          "start_pose": {"x": 1e999, "z": 1.5, "rotation": 0, "horizon": 0}, "info": {"optimal_actions": 5}}]})",
       "episodes[0].start_pose.x: number 1e999 is out of range"},
      {"too big for a float",
       R"({"episodes": [{"episode_id": "e1", "scene_id": "living_room_22", "object_category": "Sink",
          "start_pose": {"x": 1e39, "z": 1.5, "rotation": 0, "horizon": 0}, "info": {"optimal_actions": 5}}]})",
       "episodes[0].start_pose.x (episode \"e1\"): number 1e+39 is out of range"},
      {"int overflow",
       R"({"episodes": [{"episode_id": "e1", "scene_id": "living_room_22", "object_category": "Sink",
          "start_pose": {"x": 1, "z": 1.5, "rotation": 4294967296, "horizon": 0}, "info": {"optimal_actions": 5}}]})",
       "start_pose.rotation (episode \"e1\"): number 4294967296 is out of range"},
  };
  for (const auto& c : cases) {
    auto r = read_episodes(gz(std::string(c.name) + ".json.gz", c.text));
    ASSERT_FALSE(r.ok()) << c.name;
    EXPECT_NE(r.error().message.find(c.expected), std::string::npos)
        << c.name << ": " << r.error().message;
    EXPECT_NE(r.error().message.find(".json.gz"), std::string::npos) << c.name;
  }
  // Structurally fine, but wrong against the scenes.
  auto unknown_scene = read_episodes(gz("scene.json.gz", "{\"episodes\": [" +
                                                             std::string(R"({"episode_id": "e1",
      "scene_id": "kitchen_99", "object_category": "Toaster", "start_pose": {"x": 1, "z": 1, "rotation": 0,
      "horizon": 0}, "info": {"optimal_actions": 3}})") + "]}"));
  ASSERT_TRUE(unknown_scene.ok());
  auto v1 = validate_against(*unknown_scene, entries_, ProtocolConfig{}, "scene.json.gz");
  ASSERT_FALSE(v1.ok());
  EXPECT_NE(v1.error().message.find("unknown scene \"kitchen_99\""), std::string::npos);
  // (0.5, 3.0) is inside the sofa of the built-in room.
  auto blocked =
      read_episodes(gz("blocked.json.gz", "{\"episodes\": [" + std::string(R"({"episode_id": "e9",
      "scene_id": "living_room_22", "object_category": "Television", "start_pose": {"x": 0.5, "z": 3.0,
      "rotation": 0, "horizon": 0}, "info": {"optimal_actions": 3}})") +
                                              "]}"));
  ASSERT_TRUE(blocked.ok());
  auto v2 = validate_against(*blocked, entries_, ProtocolConfig{}, "blocked.json.gz");
  ASSERT_FALSE(v2.ok());
  EXPECT_NE(v2.error().message.find("episode \"e9\": start 0.50|3.00|0|0 is not a reachable state"),
            std::string::npos)
      << v2.error().message;
  // A start far outside every scene is reported as written, not wrapped round an int.
  auto far =
      read_episodes(gz("far.json.gz", "{\"episodes\": [" + std::string(R"({"episode_id": "e7",
      "scene_id": "living_room_22", "object_category": "Television", "start_pose": {"x": 1e9, "z": 3.0,
      "rotation": 0, "horizon": 0}, "info": {"optimal_actions": 3}})") +
                                          "]}"));
  ASSERT_TRUE(far.ok());
  auto v3 = validate_against(*far, entries_, ProtocolConfig{}, "far.json.gz");
  ASSERT_FALSE(v3.ok());
  EXPECT_NE(v3.error().message.find("start 1000000000.000000, 3.000000 is outside"),
            std::string::npos)
      << v3.error().message;
  // Corrupt gzip.
  testing::write_file(dir_ / "corrupt.json.gz",
                      std::string("\x1f\x8b\x08\x00garbage-garbage-garbage", 27));
  auto corrupt = read_episodes((dir_ / "corrupt.json.gz").string());
  ASSERT_FALSE(corrupt.ok());
  EXPECT_NE(corrupt.error().message.find("corrupt.json.gz"), std::string::npos);
  // No scenes.
  EXPECT_FALSE(discover_scenes((dir_ / "nothing").string()).ok());
}

}  // namespace
}  // namespace datnav
