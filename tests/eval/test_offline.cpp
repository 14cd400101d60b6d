#include "datnav/eval/offline.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "datnav/eval/runner.h"
#include "eval_fixture.h"
#include "test_files.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;
constexpr int kSize = 48;

std::string read_text(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A three-room scene set, its cache (rendered, with images) and test episodes.
class OfflineCache : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("datnav_offline_suite_" + std::to_string(getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    scenes_ = new std::string(testing::write_scene_set(*dir_));
    auto entries = discover_scenes(*scenes_);
    ASSERT_TRUE(entries.ok());
    EpisodeGenConfig gen;
    gen.per_type = 16;
    gen.seed = 3;
    auto episodes = generate_episodes(*entries, gen);
    ASSERT_TRUE(episodes.ok()) << episodes.error().message;
    episodes_ = new std::string((*dir_ / "test.json.gz").string());
    ASSERT_TRUE(write_episodes(*episodes, *episodes_, gen).ok());
    CacheBuildConfig config = build_config();
    auto summary = build_cache(config);
    ASSERT_TRUE(summary.ok()) << summary.error().message;
    EXPECT_EQ(summary->built, 3);
    EXPECT_EQ(summary->skipped, 0);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete scenes_;
    delete episodes_;
  }
  static CacheBuildConfig build_config() {
    CacheBuildConfig c;
    c.scenes_dir = *scenes_;
    c.out_dir = cache_dir();
    c.cache.render_size = kSize;
    c.cache.egl.device = "cpu";
    c.jobs = 2;
    return c;
  }
  static std::string cache_dir() { return (*dir_ / "cache").string(); }
  RunConfig run(const std::string& agent, bool render, bool cached, const std::string& out) {
    RunConfig c;
    if (cached)
      c.cache_dir = cache_dir();
    else
      c.scenes_dir = *scenes_;
    c.episodes_file = *episodes_;
    c.agent = agent;
    c.out = (*dir_ / out).string();
    c.workers = 2;
    c.seed = 9;
    c.render = render;
    c.environment.render_config.set_image_size(kSize);
    c.environment.render_config.egl.device = "cpu";
    c.environment.detector.box_jitter = 0.05f;
    c.environment.detector.confidence_noise = 0.1f;
    c.environment.detector.miss_rate = 0.1f;
    c.environment.detector.false_positive_rate = 0.05f;
    fs::remove(c.out);
    return c;
  }
  // Records sorted by episode (workers finish in any order).
  static std::vector<std::string> sorted_lines(const std::string& file) {
    std::ifstream in(file);
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    std::sort(lines.begin(), lines.end());
    return lines;
  }
  void expect_identical(const std::string& agent, bool render) {
    const std::string name = agent + (render ? "_render" : "_blind");
    auto live = run(agent, render, false, name + "_live.jsonl");
    auto cached = run(agent, render, true, name + "_cached.jsonl");
    auto a = run_evaluation(live);
    ASSERT_TRUE(a.ok()) << a.error().message;
    auto b = run_evaluation(cached);
    ASSERT_TRUE(b.ok()) << b.error().message;
    EXPECT_EQ(a->finished, 16);
    EXPECT_EQ(b->finished, 16);
    const auto x = sorted_lines(live.out), y = sorted_lines(cached.out);
    ASSERT_EQ(x.size(), 16u);
    EXPECT_EQ(x, y);
  }
  static fs::path* dir_;
  static std::string* scenes_;
  static std::string* episodes_;
};
fs::path* OfflineCache::dir_ = nullptr;
std::string* OfflineCache::scenes_ = nullptr;
std::string* OfflineCache::episodes_ = nullptr;

TEST_F(OfflineCache, RandomAgentWithRenderingGivesIdenticalRecords) {
  expect_identical("random", true);
  // Detections mattered: some episode's detector-based "seen" step is set.
  const std::string text = read_text((*dir_ / "random_render_cached.jsonl").string());
  int never = 0;
  for (std::size_t at = 0; (at = text.find("\"seen_step_detector\":-1", at)) != std::string::npos;
       ++at)
    ++never;
  EXPECT_LT(never, 16);
}

TEST_F(OfflineCache, OracleAndBlindRandomGiveIdenticalRecords) {
  expect_identical("oracle", false);
  expect_identical("random", false);
}

TEST_F(OfflineCache, DiscoveryRestartAndErrors) {
  auto found = discover_cache(cache_dir());
  ASSERT_TRUE(found.ok()) << found.error().message;
  ASSERT_EQ(found->size(), 3u);
  EXPECT_EQ((*found)[0].scene_id, "living_room_05");
  EXPECT_EQ((*found)[0].split, "train");
  EXPECT_EQ((*found)[1].split, "test");
  EXPECT_EQ((*found)[1].render_size, kSize);
  // Restart: complete scenes are skipped, a leftover .partial is redone.
  const fs::path copy = *dir_ / "restart";
  fs::copy(cache_dir(), copy, fs::copy_options::recursive);
  fs::rename(copy / "living_room_24", copy / "living_room_24.partial");
  CacheBuildConfig config = build_config();
  config.out_dir = copy.string();
  std::vector<CacheProgress> calls;
  config.progress = [&](const CacheProgress& p) { calls.push_back(p); };
  auto summary = build_cache(config);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_EQ(summary->skipped, 2);
  EXPECT_EQ(summary->built, 1);
  // Progress: the counts of the one scene left (the final ones last), then the end.
  ASSERT_GE(calls.size(), 2u);
  EXPECT_TRUE(calls.back().last);
  const CacheProgress& final_counts = calls[calls.size() - 2];
  EXPECT_FALSE(final_counts.last);
  EXPECT_EQ(final_counts.scenes_done, 1);
  EXPECT_EQ(final_counts.scenes_total, 1u);
  EXPECT_EQ(final_counts.states, summary->states);
  for (std::size_t i = 0; i + 1 < calls.size(); ++i) EXPECT_FALSE(calls[i].last);
  // The share of the work done only grows, and is all of it at the end.
  EXPECT_NEAR(final_counts.fraction, 1.0, 1e-9);
  for (std::size_t i = 0; i + 2 < calls.size(); ++i) {
    EXPECT_GE(calls[i].fraction, 0.0);
    EXPECT_LE(calls[i].fraction, calls[i + 1].fraction);
  }
  config.progress = nullptr;
  EXPECT_FALSE(fs::exists(copy / "living_room_24.partial"));
  EXPECT_EQ(read_text((copy / "living_room_24" / "graph.json").string()),
            read_text(cache_dir() + "/living_room_24/graph.json"));  // deterministic
  // Other settings are not "complete": a different size is rebuilt.
  config.cache.render_size = 0;
  config.scene_ids = {"living_room_22"};
  summary = build_cache(config);
  ASSERT_TRUE(summary.ok());
  EXPECT_EQ(summary->built, 1);
  config.scene_ids = {"kitchen_99"};
  summary = build_cache(config);
  ASSERT_FALSE(summary.ok());
  EXPECT_NE(summary.error().message.find("kitchen_99"), std::string::npos);
  // A scene missing from the cache, named in the message.
  fs::remove_all(copy / "living_room_24");
  auto episodes = read_episodes(*episodes_);
  ASSERT_TRUE(episodes.ok());
  auto cache = discover_cache(copy.string());
  ASSERT_TRUE(cache.ok());
  auto valid = validate_against_cache(*episodes, *cache, ProtocolConfig{}, *episodes_);
  ASSERT_FALSE(valid.ok());
  EXPECT_NE(valid.error().message.find("living_room_24"), std::string::npos);
  // A run with another render size than the cache's is refused before it starts.
  auto c = run("random", true, true, "wrong_size.jsonl");
  c.environment.render_config.set_image_size(64);
  auto wrong = run_evaluation(c);
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.error().message.find("--size"), std::string::npos) << wrong.error().message;
  auto empty = discover_cache((*dir_ / "nothing_here").string());
  ASSERT_FALSE(empty.ok());
}

// The jobs take the scenes largest first (metadata.reachable_positions), the
// ones that do not say last in id order; one job runs them one after another,
// so the order shows in the times the caches were written.
TEST_F(OfflineCache, ScenesAreCachedLargestFirst) {
  const fs::path scenes = *dir_ / "sized_scenes";
  fs::copy(*scenes_, scenes, fs::copy_options::recursive);
  const std::vector<std::pair<std::string, int>> sizes = {{"living_room_05", 12},
                                                          {"living_room_24", 340}};
  for (const auto& [id, positions] : sizes) {
    const fs::path file = scenes / id / "scene.json";
    std::string text = read_text(file.string());
    ASSERT_EQ(text.find("\"metadata\""), std::string::npos);  // a primitive room says nothing
    ASSERT_EQ(text.front(), '{');
    text.insert(1, "\"metadata\": {\"reachable_positions\": " + std::to_string(positions) + "}, ");
    std::ofstream(file, std::ios::binary) << text;
  }
  auto entries = discover_scenes(scenes.string());
  ASSERT_TRUE(entries.ok()) << entries.error().message;
  ASSERT_EQ(entries->size(), 3u);
  EXPECT_EQ((*entries)[0].reachable_positions, 12);   // living_room_05
  EXPECT_EQ((*entries)[1].reachable_positions, 0);    // living_room_22: not said
  EXPECT_EQ((*entries)[2].reachable_positions, 340);  // living_room_24
  CacheBuildConfig config = build_config();
  config.scenes_dir = scenes.string();
  config.out_dir = (*dir_ / "sized_cache").string();
  config.cache.render_size = 0;
  config.jobs = 1;
  auto summary = build_cache(config);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  ASSERT_EQ(summary->built, 3);
  std::vector<std::pair<fs::file_time_type, std::string>> written;
  for (const auto& id : {"living_room_05", "living_room_22", "living_room_24"})
    written.emplace_back(fs::last_write_time(fs::path(config.out_dir) / id / "cache.json"), id);
  std::sort(written.begin(), written.end());
  EXPECT_EQ(written[0].second, "living_room_24");
  EXPECT_EQ(written[1].second, "living_room_05");
  EXPECT_EQ(written[2].second, "living_room_22");
  // The order does not change what a scene's cache holds.
  for (const auto& id : {"living_room_05", "living_room_24"}) {
    EXPECT_EQ(read_text(config.out_dir + "/" + id + "/graph.json"),
              read_text(cache_dir() + "/" + id + "/graph.json"))
        << id;
  }
}

TEST_F(OfflineCache, ExportWritesEveryScene) {
  ExportConfig config;
  config.cache_dir = cache_dir();
  config.out_dir = (*dir_ / "export").string();
  config.episode_files = {*episodes_};
  std::vector<ExportProgress> calls;
  config.progress = [&](const ExportProgress& p) { calls.push_back(p); };
  auto summary = export_offline(config);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_EQ(summary->scenes, 3);
  // One call per scene, then the end.
  ASSERT_EQ(calls.size(), 4u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_FALSE(calls[i].last);
    EXPECT_EQ(calls[i].scenes_done, i + 1);
    EXPECT_EQ(calls[i].scenes_total, 3u);
    if (i > 0) {
      EXPECT_GT(calls[i].bytes, calls[i - 1].bytes);
    }
  }
  EXPECT_TRUE(calls[3].last);
  EXPECT_EQ(summary->episodes, 16);
  for (const char* folder : {"FloorPlan205", "FloorPlan222", "FloorPlan224"}) {
    for (const char* file :
         {"graph.json", "grid.json", "visible_object_map_1.5.json", "optimal_action.json",
          "images.hdf5", "detr_features_22cls.hdf5", "det_feature_categories.hdf5"})
      EXPECT_TRUE(fs::exists(*dir_ / "export" / folder / file)) << folder << "/" << file;
    // The DOA / HOZ name is the same file (a hard link).
    EXPECT_TRUE(fs::equivalent(*dir_ / "export" / folder / "detr_features_22cls.hdf5",
                               *dir_ / "export" / folder / "det_feature_categories.hdf5"));
  }
  ASSERT_EQ(summary->split_files.size(), 2u);
  EXPECT_EQ(summary->split_files[0], "test_val_split/living_room_test.json");
  EXPECT_EQ(summary->split_files[1], "test_val_split/living_room_test_22.pkl");
  // Fewer than the DAT code's 250 episodes per room type, and a cache not at 300 px: said.
  ASSERT_FALSE(summary->warnings.empty());
  bool count_said = false;
  for (const auto& w : summary->warnings)
    count_said |= w.find("living_room_test_22.pkl holds 16 episodes") != std::string::npos;
  EXPECT_TRUE(count_said);
}

}  // namespace
}  // namespace datnav
