#include "datnav/env/state_cache.h"

#include "datnav/env/cached_environment.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <thread>

#include "datnav/nav/world.h"
#include "datnav/render/detector.h"
#include "datnav/render/pixel_visibility.h"
#include "datnav/render/renderer.h"
#include "hand_room.h"
#include "test_files.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;

constexpr int kSize = 48;  // small renders keep the test fast

// One cache of the hand room shared by the read-back tests of this process.
class StateCacheTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto world = make_world(testing::make_hand_room());
    ASSERT_TRUE(world.ok()) << world.error().message;
    world_ = std::move(world).value().release();
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("datnav_StateCacheTest_" + std::to_string(getpid())));
    fs::remove_all(*dir_);
    StateCacheConfig config;
    config.render_size = kSize;
    config.egl.device = "cpu";
    int calls = 0, last_total = 0;
    auto written =
        write_state_cache(*world_, (*dir_ / "hand_room").string(),
                          {"hand_room", "bedroom", "test", 22}, config, [&](int done, int total) {
                            ++calls;
                            last_total = total;
                            EXPECT_EQ(done, calls);
                          });
    ASSERT_TRUE(written.ok()) << written.error().message;
    EXPECT_EQ(last_total, world_->graph.state_count());
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete world_;
  }
  static StateCache read() {
    auto cache = read_state_cache((*dir_ / "hand_room").string());
    EXPECT_TRUE(cache.ok()) << cache.error().message;
    return std::move(cache).value();
  }
  static World* world_;
  static fs::path* dir_;
};
World* StateCacheTest::world_ = nullptr;
fs::path* StateCacheTest::dir_ = nullptr;

TEST_F(StateCacheTest, StatesAndTransitionsFollowTheNavGraph) {
  const StateCache c = read();
  // 213 reachable positions worked out by hand (hand_room.h), 8 x 2 states each.
  ASSERT_EQ(c.state_count(), 213 * 16);
  EXPECT_EQ(c.info.room_type, "bedroom");
  EXPECT_EQ(c.info.floorplan, 22);
  EXPECT_EQ(c.render_size, kSize);
  EXPECT_EQ(c.image_size, kSize);
  ASSERT_EQ(c.objects.size(), 3u);
  EXPECT_EQ(c.objects[1].id, "Bowl_0");
  EXPECT_EQ(c.objects[1].target, *target_category_index("Bowl"));
  EXPECT_NEAR(c.objects[1].centre.y(), 1.05f, 1e-3f);
  const NavGraph& g = world_->graph;
  for (int s = 0; s < c.state_count(); ++s) {
    ASSERT_EQ(c.poses[s], g.pose(s));
    ASSERT_EQ(c.state_index(c.poses[s]), s);
    // The cache was filled with motion.h's step(); NavGraph::next is the independent reference.
    for (Action a : kAllActions) ASSERT_EQ(c.next(s, a), g.next(s, a)) << s;
  }
  AgentPose off = testing::at(2.0f, 2.0f, 0);  // under the shelf
  EXPECT_EQ(c.state_index(off), -1);
  off = testing::at(1.0f, 1.0f, 10);  // off the rotation set
  EXPECT_EQ(c.state_index(off), -1);
}

TEST_F(StateCacheTest, VisibilityMatchesTheOracleAndTheRenderer) {
  const StateCache c = read();
  auto renderer = Renderer::create(*world_->scene, [] {
    RenderConfig rc;
    rc.set_image_size(kSize);
    rc.egl.device = "cpu";
    return rc;
  }());
  ASSERT_TRUE(renderer.ok()) << renderer.error().message;
  const Detector detector(*world_->scene);
  StateImageReader images = std::move(StateImageReader::open(c)).value();
  std::vector<std::uint8_t> rgb;
  int seen = 0;
  for (int s = 0; s < c.state_count(); s += 37) {
    const AgentPose pose = c.poses[s];
    const auto ray = world_->visibility.visible_objects(world_->physics, pose);
    EXPECT_EQ(std::vector<int>(c.ray_objects.begin() + c.ray_offsets[s],
                               c.ray_objects.begin() + c.ray_offsets[s + 1]),
              ray);
    std::uint32_t bits = 0;
    for (int o : ray) {
      if (c.objects[o].target >= 0) bits |= 1u << c.objects[o].target;
    }
    EXPECT_EQ(c.ray_targets[s], bits);
    seen += !ray.empty();
    const Frame& frame = renderer->render(pose, world_->protocol, kSensorAll);
    EXPECT_EQ(std::vector<int>(c.pixel_objects.begin() + c.pixel_offsets[s],
                               c.pixel_objects.begin() + c.pixel_offsets[s + 1]),
              pixel_visible_objects(frame, 3));
    const Detections d = detector.detect(frame, 0);
    for (int k = 0; k < kNumTargetCategories; ++k) {
      const std::size_t i = std::size_t(s) * kNumTargetCategories + k;
      EXPECT_EQ(c.det_object[i], d[k].present ? d[k].object : -1);
      EXPECT_EQ(c.det_pixels[i], d[k].pixels);
      EXPECT_EQ(c.det_confidence[i], d[k].confidence);
      for (int j = 0; j < 4; ++j) EXPECT_EQ(float(c.det_box[i * 4 + j]), d[k].box[j]);
    }
    ASSERT_TRUE(images.read(s, rgb).ok());
    EXPECT_EQ(rgb, frame.rgb) << "state " << s;
  }
  EXPECT_GT(seen, 5);  // the sample really covers states that see something
}

TEST_F(StateCacheTest, OptimalActionsAreShortestPathsFirstSteps) {
  const StateCache c = read();
  const NavGraph& g = world_->graph;
  for (const char* category : {"Bowl", "GarbageCan"}) {
    const int k = *target_category_index(category);
    const auto goal = world_->visibility.states_seeing(world_->physics, g, category);
    for (int s = 0; s < c.state_count(); s += 53) {
      const PathResult path = shortest_path(g, s, goal);  // independent forward BFS
      const std::size_t i = std::size_t(s) * kNumTargetCategories + k;
      ASSERT_TRUE(path.found);
      EXPECT_EQ(c.distance[i], path.optimal_actions - 1) << category << " " << s;
      // The first action of a shortest path: stepping it lowers the distance by one.
      const Action a = static_cast<Action>(c.optimal_action[i]);
      if (path.optimal_actions == 1) {
        EXPECT_EQ(a, Action::Done);
      } else {
        const int t = g.next(s, a);
        EXPECT_EQ(c.distance[std::size_t(t) * kNumTargetCategories + k], c.distance[i] - 1);
      }
    }
  }
  // A category absent from the room: -1 everywhere.
  const int toaster = *target_category_index("Toaster");
  EXPECT_EQ(c.optimal_action[toaster], -1);
  EXPECT_EQ(c.distance[toaster], -1);
}

TEST_F(StateCacheTest, BadCachesAreRefusedNamingTheFile) {
  const fs::path dir = testing::temp_folder();
  fs::copy(*dir_ / "hand_room", dir / "copy", fs::copy_options::recursive);
  // Another format.
  {
    std::ifstream in(dir / "copy" / "cache.json");
    std::string text((std::istreambuf_iterator<char>(in)), {});
    const auto at = text.find(kStateCacheFormat);
    ASSERT_NE(at, std::string::npos);
    text.replace(at, std::string(kStateCacheFormat).size(), "datnav-state-cache/0");
    testing::write_file(dir / "other" / "cache.json", text);
    fs::copy(dir / "copy" / "states.h5", dir / "other" / "states.h5");
  }
  auto other = read_state_cache((dir / "other").string());
  ASSERT_FALSE(other.ok());
  EXPECT_NE(other.error().message.find("cache.json"), std::string::npos);
  EXPECT_NE(other.error().message.find("datnav-state-cache/0"), std::string::npos);
  // Corrupt HDF5.
  fs::resize_file(dir / "copy" / "states.h5", 1000);
  auto corrupt = read_state_cache((dir / "copy").string());
  ASSERT_FALSE(corrupt.ok());
  EXPECT_NE(corrupt.error().message.find("states.h5"), std::string::npos)
      << corrupt.error().message;
  // Interrupted: only the .partial folder exists.
  fs::create_directories(dir / "cut.partial");
  fs::create_directories(dir / "cut");
  auto cut = read_state_cache((dir / "cut").string());
  ASSERT_FALSE(cut.ok());
  EXPECT_NE(cut.error().message.find("interrupted"), std::string::npos) << cut.error().message;
  auto missing = read_state_cache((dir / "nothing").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("nothing"), std::string::npos);
}

TEST_F(StateCacheTest, CacheJsonFieldsAreRangeCheckedNamingTheField) {
  std::ifstream in(*dir_ / "hand_room" / "cache.json");
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  const std::string file = "some/cache.json";
  auto good = parse_state_cache_meta(text, file);
  ASSERT_TRUE(good.ok()) << good.error().message;
  auto full = read_state_cache((*dir_ / "hand_room").string());
  ASSERT_TRUE(full.ok());
  EXPECT_EQ(good->states, full->state_count());
  EXPECT_EQ(good->cache.render_size, kSize);
  EXPECT_EQ(good->cache.objects.size(), full->objects.size());
  EXPECT_EQ(good->cache.protocol.grid_size, full->protocol.grid_size);

  // Each edit of the real file, and the field the message must name.
  const nlohmann::json original = nlohmann::json::parse(text);
  struct Case {
    std::function<void(nlohmann::json&)> edit;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {[](auto& j) { j["render_size"] = 1e9; }, "render_size: must be an integer"},
      {[](auto& j) { j["render_size"] = 3000000000LL; }, "render_size: number 3000000000"},
      {[](auto& j) { j["render_size"] = -4; }, "render_size: -4 is out of range"},
      {[](auto& j) { j["states"] = 0; }, "states: 0 is out of range"},
      {[](auto& j) { j.erase("states"); }, "states: missing"},
      {[](auto& j) { j["protocol"]["body"]["radius"] = 1e39; }, "protocol.body.radius: number"},
      {[](auto& j) { j["protocol"]["rotate_step_deg"] = 7; }, "protocol: rotate_step_deg"},
      {[](auto& j) {
         j["objects"][0]["centre"] = {1, 2};
       },
       "objects[0].centre: needs 3"},
      {[](auto& j) { j["objects"][0]["centre"][1] = "x"; }, "objects[0].centre[1]"},
      {[](auto& j) { j["objects"][0]["id"] = 5; }, "objects[0].id: must be a string"},
      {[](auto& j) { j["objects"] = 5; }, "objects: must be an array"},
      {[](auto& j) { j["scene_id"] = nullptr; }, "scene_id: must be a string"},
      {[](auto& j) { j = nlohmann::json::array(); }, "the file: must be an object"},
  };
  for (const auto& c : cases) {
    nlohmann::json edited = original;
    c.edit(edited);
    auto bad = parse_state_cache_meta(edited.dump(), file);
    ASSERT_FALSE(bad.ok()) << c.expected;
    EXPECT_EQ(bad.error().message.rfind(file + ": ", 0), 0u) << bad.error().message;
    EXPECT_NE(bad.error().message.find(c.expected), std::string::npos) << bad.error().message;
  }
  // A number too large for any type in the text itself (nlohmann cannot hold it).
  std::string huge = text;
  const auto at = huge.find("\"render_size\"");
  ASSERT_NE(at, std::string::npos);
  huge.insert(huge.find(':', at) + 1, " 1e999, \"x\":");
  auto overflow = parse_state_cache_meta(huge, file);
  ASSERT_FALSE(overflow.ok());
  EXPECT_NE(overflow.error().message.find("render_size"), std::string::npos)
      << overflow.error().message;
}

TEST_F(StateCacheTest, AnApartmentsCacheHasRobothorsRowsWithTheSameTablesPerCategory) {
  // The hand room as an apartment: the same geometry, so each category's
  // column must equal the ai2thor cache's, at RoboTHOR's row.
  Scene scene = testing::make_hand_room();
  scene.room_type = "apartment";
  auto world = make_world(std::move(scene));
  ASSERT_TRUE(world.ok()) << world.error().message;
  const fs::path dir = testing::temp_folder();
  StateCacheConfig config;
  config.render_size = kSize;
  config.image_size = 0;
  config.egl.device = "cpu";
  auto written = write_state_cache(**world, (dir / "apartment").string(),
                                   {"apartment", "apartment", "test", 76}, config);
  ASSERT_TRUE(written.ok()) << written.error().message;
  auto read_back = read_state_cache((dir / "apartment").string());
  ASSERT_TRUE(read_back.ok()) << read_back.error().message;
  const StateCache& robo = *read_back;
  const StateCache thor = read();
  EXPECT_EQ(thor.target_set, "ai2thor");
  EXPECT_EQ(thor.target_count(), 22);
  EXPECT_EQ(robo.target_set, "robothor");
  ASSERT_EQ(robo.target_count(), 13);
  const std::size_t n = std::size_t(robo.state_count());
  ASSERT_EQ(n, std::size_t(thor.state_count()));
  EXPECT_EQ(robo.det_object.size(), n * 13);
  EXPECT_EQ(robo.optimal_action.size(), n * 13);
  EXPECT_EQ(robo.det_box.size(), n * 13 * 4);
  // Objects 1 Bowl (robothor row 4) and 2 GarbageCan (row 5); the shelf is none.
  EXPECT_EQ(robo.objects[0].target, -1);
  EXPECT_EQ(robo.objects[1].target, 4);
  EXPECT_EQ(robo.objects[2].target, 5);
  const TargetSet& set = robothor_target_set();
  for (int k = 0; k < 13; ++k) {
    const auto t = target_category_index(set[k]);  // its ai2thor column, if any
    for (std::size_t s = 0; s < n; s += 41) {
      const std::size_t i = s * 13 + k;
      if (!t) {  // not an ai2thor target: absent from this room as well
        EXPECT_EQ(robo.det_object[i], -1) << set[k];
        EXPECT_EQ(robo.optimal_action[i], -1) << set[k];
        continue;
      }
      const std::size_t j = s * 22 + std::size_t(*t);
      EXPECT_EQ(robo.det_object[i], thor.det_object[j]) << set[k] << " " << s;
      EXPECT_EQ(robo.det_pixels[i], thor.det_pixels[j]);
      EXPECT_EQ(robo.det_confidence[i], thor.det_confidence[j]);
      EXPECT_EQ(robo.optimal_action[i], thor.optimal_action[j]) << set[k] << " " << s;
      EXPECT_EQ(robo.distance[i], thor.distance[j]);
      EXPECT_EQ((robo.ray_targets[s] >> k) & 1u, (thor.ray_targets[s] >> *t) & 1u);
    }
  }
  // The cached environment serves 13 rows and RoboTHOR's names.
  EnvironmentConfig ec;
  ec.render_config.set_image_size(kSize);
  auto env = make_cached_environment(robo, ec);
  ASSERT_TRUE(env.ok()) << env.error().message;
  EXPECT_EQ((*env)->target_set().name, "robothor");
  const Observation& o = (*env)->reset(robo.poses[0], 4, 1);
  EXPECT_EQ(o.target_name, "Bowl");
  EXPECT_EQ(o.detections.size(), 13u);

  // A cache.json from before target sets has no "target_set": ai2thor.
  std::ifstream in(*dir_ / "hand_room" / "cache.json");
  nlohmann::json meta = nlohmann::json::parse(in);
  meta.erase("target_set");
  auto old = parse_state_cache_meta(meta.dump(), "old/cache.json");
  ASSERT_TRUE(old.ok()) << old.error().message;
  EXPECT_EQ(old->cache.target_set, "ai2thor");
  EXPECT_EQ(old->cache.objects[1].target, *target_category_index("Bowl"));
  meta["target_set"] = "habitat";
  auto bad = parse_state_cache_meta(meta.dump(), "bad/cache.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("bad/cache.json: target_set: \"habitat\" is not a target set"),
            std::string::npos)
      << bad.error().message;
}

TEST_F(StateCacheTest, AFullDiskIsAnErrorNamingTheFileNotACrash) {
  const fs::path dir = testing::temp_folder();
  // Small limits fill images.h5 (rows written while rendering), larger ones states.h5.
  for (long limit : {20000L, 300000L}) {
    const fs::path out = dir / ("full" + std::to_string(limit));
    const auto child = testing::run_with_file_size_limit(
        limit,
        [&](std::string& message) {
          StateCacheConfig config;
          config.render_size = kSize;
          config.compression = 0;
          config.egl.device = "cpu";
          auto written = write_state_cache(*world_, out.string(), {"full", "", "", 0}, config);
          if (written) return 0;
          message = written.error().message;
          return 1;
        },
        /*run_exit_handlers=*/true);
    EXPECT_EQ(child.signal, 0) << "limit " << limit << ": killed by signal " << child.signal;
    EXPECT_EQ(child.exit_code, 1) << "limit " << limit << ": " << child.output;
    EXPECT_NE(child.output.find(".h5"), std::string::npos) << child.output;
    EXPECT_NE(child.output.find("disk full"), std::string::npos) << child.output;
    // Nothing half-written is left where a later run would trust it.
    EXPECT_FALSE(fs::exists(out)) << limit;
    EXPECT_FALSE(fs::exists(out.string() + ".partial")) << limit;
    EXPECT_FALSE(read_state_cache(out.string()).ok());
  }
}

TEST_F(StateCacheTest, WithoutRenderingOnlyTablesAreWritten) {
  const fs::path dir = testing::temp_folder();
  StateCacheConfig config;
  config.render_size = 0;
  ASSERT_TRUE(
      write_state_cache(*world_, (dir / "blind").string(), {"blind", "", "", 0}, config).ok());
  EXPECT_FALSE(fs::exists(dir / "blind.partial"));
  EXPECT_FALSE(fs::exists(dir / "blind" / "images.h5"));
  const StateCache c = std::move(read_state_cache((dir / "blind").string())).value();
  EXPECT_EQ(c.render_size, 0);
  EXPECT_TRUE(c.det_object.empty());
  EXPECT_EQ(c.ray_targets, read().ray_targets);
  EXPECT_FALSE(StateImageReader::open(c).ok());
  // Images need rendering.
  config.image_size = 32;
  EXPECT_FALSE(write_state_cache(*world_, (dir / "x").string(), {}, config).ok());
}

TEST_F(StateCacheTest, FeaturesAreStoredPerStateInOrder) {
  const fs::path dir = testing::temp_folder();
  StateCacheConfig config;
  config.render_size = 16;
  config.image_size = 0;
  config.egl.device = "cpu";
  // Two features: the image's byte sum and the call number (checks the state order).
  int calls = 0;
  auto features = [&](const std::uint8_t* rgb, int w, int h) -> Expected<std::vector<float>> {
    double sum = 0;
    for (int i = 0; i < w * h * 3; ++i) sum += rgb[i];
    return std::vector<float>{float(sum), float(calls++)};
  };
  ASSERT_TRUE(write_state_cache(*world_, (dir / "f").string(), {"f", "", "", 0}, config, {},
                                features, "test:sum")
                  .ok());
  const StateCache c = std::move(read_state_cache((dir / "f").string())).value();
  EXPECT_EQ(c.feature_size, 2);
  EXPECT_EQ(c.features_spec, "test:sum");
  auto rows = read_state_features(c);
  ASSERT_TRUE(rows.ok()) << rows.error().message;
  ASSERT_EQ(rows->size(), std::size_t(c.state_count()) * 2);
  RenderConfig rc;
  rc.set_image_size(16);
  rc.egl.device = "cpu";
  auto renderer = Renderer::create(*world_->scene, rc);
  ASSERT_TRUE(renderer.ok());
  for (int s = 0; s < c.state_count(); s += 101) {
    const Frame& frame = renderer->render(c.poses[s], world_->protocol, kSensorRgb);
    double sum = 0;
    for (std::uint8_t v : frame.rgb) sum += v;
    EXPECT_EQ((*rows)[s * 2], float(sum)) << s;
    EXPECT_EQ((*rows)[s * 2 + 1], float(s));
  }
  // The cached environment serves the rows as Observation::features when the
  // run asks for this spec (and reads no image), and not for another spec.
  EnvironmentConfig ec;
  ec.render_config.set_image_size(16);
  ec.cached_features_spec = "test:sum";
  auto env = make_cached_environment(c, ec);
  ASSERT_TRUE(env.ok()) << env.error().message;
  const Observation& o = (*env)->reset(c.poses[101], 0, 1);
  ASSERT_NE(o.features, nullptr);
  EXPECT_EQ(o.feature_count, 2);
  ASSERT_NE(o.features_spec, nullptr);
  EXPECT_EQ(*o.features_spec, "test:sum");
  EXPECT_EQ(o.features[1], 101.0f);
  EXPECT_EQ(o.rgb, nullptr);
  ec.cached_features_spec = "another:encoder";
  auto plain = make_cached_environment(c, ec);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ((*plain)->reset(c.poses[101], 0, 1).features, nullptr);
  // One shared cache for many environments: load_cache_tables() reads the
  // features once, and every environment serves them from that one table.
  ec.cached_features_spec = "test:sum";
  StateCache loaded = c;
  ASSERT_EQ(loaded.feature_rows, nullptr);
  ASSERT_TRUE(load_cache_tables(loaded, ec).ok());
  ASSERT_NE(loaded.feature_rows, nullptr);
  const auto* table = loaded.feature_rows.get();
  ASSERT_TRUE(load_cache_tables(loaded, ec).ok());  // once: the same table
  EXPECT_EQ(loaded.feature_rows.get(), table);
  auto shared = std::make_shared<const StateCache>(std::move(loaded));
  auto first = make_cached_environment(shared, ec);
  auto second = make_cached_environment(shared, ec);
  ASSERT_TRUE(first.ok() && second.ok());
  const float* a = (*first)->reset(c.poses[202], 0, 1).features;
  const float* b = (*second)->reset(c.poses[202], 0, 1).features;
  EXPECT_EQ(a, table->data() + 202 * 2);  // no copy of the table
  EXPECT_EQ(a, b);
  EXPECT_EQ(a[1], 202.0f);
  EXPECT_EQ(shared.use_count(), 3);  // the two environments hold the cache itself
  // A shared cache without the table still serves it (read into a private
  // copy), and the shared one is left as it was.
  auto unloaded = std::make_shared<const StateCache>(c);
  auto own = make_cached_environment(unloaded, ec);
  ASSERT_TRUE(own.ok()) << own.error().message;
  EXPECT_EQ((*own)->reset(c.poses[101], 0, 1).features[1], 101.0f);
  EXPECT_EQ(unloaded->feature_rows, nullptr);
  EXPECT_EQ(unloaded.use_count(), 1);
  EXPECT_FALSE(make_cached_environment(std::shared_ptr<const StateCache>(), ec).ok());
  // A truncated features.h5 opened from a worker thread (as eval's workers do):
  // one error naming the file, and nothing printed by HDF5 (its error printing
  // is a per-thread setting).
  fs::resize_file(dir / "f" / "features.h5", 64);
  ec.cached_features_spec = "test:sum";
  std::string message;
  ::testing::internal::CaptureStderr();
  std::thread([&] {
    auto broken = open_cached_environment((dir / "f").string(), ec);
    message = broken.ok() ? "" : broken.error().message;
  }).join();
  const std::string printed = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(message.find("features.h5"), std::string::npos) << message;
  EXPECT_EQ(printed, "");

  // An encoder whose length changes is an error naming the flag.
  auto ragged = [&](const std::uint8_t*, int, int) -> Expected<std::vector<float>> {
    return std::vector<float>(calls++ % 2 ? 3 : 2, 0.0f);
  };
  auto bad = write_state_cache(*world_, (dir / "g").string(), {}, config, {}, ragged);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("--features"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "g"));
}

}  // namespace
}  // namespace datnav
