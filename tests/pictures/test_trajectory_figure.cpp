// Trajectory figures on the hand room (tests/support/hand_room.h), where every
// position's pixel follows from the map geometry: path pixels and phase
// colours at known coordinates, markers, the record checks, the comparison
// and the picking rules.
#include "datnav/pictures/trajectory_figure.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "datnav/nav/world.h"
#include "hand_room.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;
using testing::at;

const ProtocolConfig kProtocol{};

std::string key(float x, float z, int rotation, int horizon = 0) {
  return state_key(at(x, z, rotation, horizon), kProtocol);
}

// Start (0.5, 1.0) facing +z; two moves north to (0.5, 1.5) (search: the
// detector first sees the target after step 2), a left turn to +x, two moves
// to (1.0, 1.5) (navigate), a half turn to -z, five moves to (1.0, 0.25),
// a MoveAhead blocked by the south wall (step 14: a collision), Done.
EpisodeRecord hand_record(const World& world) {
  EpisodeRecord r;
  r.episode_id = "hand_1";
  r.scene_id = "hand_room";
  r.room_type = "bedroom";
  r.object_category = "GarbageCan";
  r.agent = "hand";
  auto add = [&](const char* action, float x, float z, int rotation) {
    r.actions.emplace_back(action);
    r.poses.push_back(key(x, z, rotation));
  };
  r.poses.push_back(key(0.5f, 1.0f, 0));
  add("MoveAhead", 0.5f, 1.25f, 0);
  add("MoveAhead", 0.5f, 1.5f, 0);
  add("RotateLeft", 0.5f, 1.5f, 45);
  add("RotateLeft", 0.5f, 1.5f, 90);
  add("MoveAhead", 0.75f, 1.5f, 90);
  add("MoveAhead", 1.0f, 1.5f, 90);
  add("RotateLeft", 1.0f, 1.5f, 135);
  add("RotateLeft", 1.0f, 1.5f, 180);
  for (float z : {1.25f, 1.0f, 0.75f, 0.5f, 0.25f}) add("MoveAhead", 1.0f, z, 180);
  add("MoveAhead", 1.0f, 0.25f, 180);  // blocked: z = 0 is inside the wall's clearance
  add("Done", 1.0f, 0.25f, 180);
  r.length = int(r.actions.size());
  r.seen_step_detector = 2;
  r.seen_step_gt = 3;
  r.collisions = 1;
  r.called_done = true;
  auto path = path_to_category(world, at(0.5f, 1.0f, 0), "GarbageCan");
  r.optimal = path ? path->optimal_actions : -1;
  return r;
}

double colour_distance(const std::array<std::uint8_t, 3>& a, const Colour& b) {
  return std::sqrt(std::pow(a[0] - b[0], 2.0) + std::pow(a[1] - b[1], 2.0) +
                   std::pow(a[2] - b[2], 2.0));
}

// The pixel of world (x, z) on the figure.
std::array<std::uint8_t, 3> pixel_at(const TrajectoryFigure& f, float x, float z) {
  const Eigen::Vector2f p = f.pixel_of(x, z);
  return f.picture.at(int(std::floor(p.x())), int(std::floor(p.y())));
}

// Whether a pixel within `radius` of world (x, z) has colour `c` (within 12).
bool colour_near(const TrajectoryFigure& f, float x, float z, const Colour& c, int radius) {
  const Eigen::Vector2f p = f.pixel_of(x, z);
  for (int dy = -radius; dy <= radius; ++dy)
    for (int dx = -radius; dx <= radius; ++dx) {
      const int u = int(p.x()) + dx, v = int(p.y()) + dy;
      if (u < 0 || v < 0 || u >= f.picture.width || v >= f.picture.height) continue;
      if (colour_distance(f.picture.at(u, v), c) < 12) return true;
    }
  return false;
}

// DATNAV_FIGURE_DIR=DIR keeps the pictures for a person to look at.
void save_for_viewing(const Picture& p, const std::string& name) {
  if (const char* dir = std::getenv("DATNAV_FIGURE_DIR")) {
    EXPECT_TRUE(write_picture_png((fs::path(dir) / name).string(), p));
  }
}

class TrajectoryFigureTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    setenv("LP_NUM_THREADS", "1", 0);
    auto w = make_world(testing::make_hand_room());
    ASSERT_TRUE(w) << w.error().message;
    world_ = std::move(w).value().release();
    auto m = render_base_map(*world_, 100.0f, "cpu");
    ASSERT_TRUE(m) << m.error().message;
    map_ = new BaseMap(std::move(m).value());
  }
  static void TearDownTestSuite() {
    delete map_;
    delete world_;
  }
  static World* world_;
  static BaseMap* map_;
};
World* TrajectoryFigureTest::world_ = nullptr;
BaseMap* TrajectoryFigureTest::map_ = nullptr;

TEST_F(TrajectoryFigureTest, BaseMapGeometryPutsTheRoomWhereItIs) {
  // 100 px per metre: 1 cm per pixel; the room's 4 m interior spans 400 pixels.
  EXPECT_NEAR(map_->metres_per_pixel, 0.01f, 1e-6f);
  const Eigen::Vector2f a = map_->pixel_of(0.0f, 0.0f), b = map_->pixel_of(4.0f, 4.0f);
  EXPECT_NEAR(b.x() - a.x(), 400.0f, 0.01f);
  EXPECT_NEAR(b.y() - a.y(), 400.0f, 0.01f);
  // Outside the walls nothing is drawn: white.
  EXPECT_EQ(map_->picture.at(1, 1), (std::array<std::uint8_t, 3>{255, 255, 255}));
}

TEST_F(TrajectoryFigureTest, PathPixelsAndPhaseColoursAtKnownCoordinates) {
  const EpisodeRecord r = hand_record(*world_);
  ASSERT_GT(r.optimal, 0);
  FigureStyle style;
  auto f = draw_trajectory(*world_, *map_, r, style, "hand");
  ASSERT_TRUE(f) << f.error().message;
  save_for_viewing(f->picture, "hand_figure.png");
  // Step 1 (0.5, 1.0) -> (0.5, 1.25), before the detector's first sight: search.
  EXPECT_LT(colour_distance(pixel_at(*f, 0.5f, 1.125f), kSearchColour), 12);
  EXPECT_LT(colour_distance(pixel_at(*f, 0.5f, 1.375f), kSearchColour), 12);
  // Step 5 (0.5, 1.5) -> (0.75, 1.5), after it: navigate.
  EXPECT_LT(colour_distance(pixel_at(*f, 0.625f, 1.5f), kNavigateColour), 12);
  // Step 10 (1.0, 1.0) -> (1.0, 0.75): navigate.
  EXPECT_LT(colour_distance(pixel_at(*f, 1.0f, 0.875f), kNavigateColour), 12);
  // Far from the path: neither colour.
  for (auto [x, z] : {std::pair{3.0f, 3.0f}, std::pair{0.75f, 1.125f}, std::pair{3.0f, 0.5f}}) {
    EXPECT_GT(colour_distance(pixel_at(*f, x, z), kSearchColour), 60) << x << "," << z;
    EXPECT_GT(colour_distance(pixel_at(*f, x, z), kNavigateColour), 60) << x << "," << z;
  }
  // The start disc is white at its centre.
  EXPECT_EQ(pixel_at(*f, 0.5f, 1.0f), (std::array<std::uint8_t, 3>{255, 255, 255}));
  // The collision of step 14 is marked 0.1 m ahead of (1.0, 0.25) towards -z.
  EXPECT_LT(colour_distance(pixel_at(*f, 1.0f, 0.15f), kCollisionColour), 12);
  // First sights at (0.5, 1.5): detector (magenta diamond) and ground truth (square).
  EXPECT_TRUE(colour_near(*f, 0.5f, 1.5f, Colour{200, 0, 200}, 8));
  EXPECT_TRUE(colour_near(*f, 0.5f, 1.5f, Colour{0, 170, 200}, 8));
  // The garbage can's south edge (z = 2.25) is outlined in the target colour.
  EXPECT_LT(colour_distance(pixel_at(*f, 2.0f, 2.25f), kTargetColour), 12);
}

TEST_F(TrajectoryFigureTest, GroundTruthPhaseMovesTheBoundary) {
  EpisodeRecord r = hand_record(*world_);
  r.seen_step_gt = 5;  // the ground truth sees it only after step 5
  FigureStyle style;
  style.seen = SeenDefinition::GroundTruth;
  auto f = draw_trajectory(*world_, *map_, r, style, "hand");
  ASSERT_TRUE(f) << f.error().message;
  EXPECT_LT(colour_distance(pixel_at(*f, 0.625f, 1.5f), kSearchColour), 12);    // step 5
  EXPECT_LT(colour_distance(pixel_at(*f, 0.875f, 1.5f), kNavigateColour), 12);  // step 6
}

TEST_F(TrajectoryFigureTest, GoalPositionsAreShaded) {
  const EpisodeRecord r = hand_record(*world_);
  auto path = episode_path(*world_, r, "hand");
  ASSERT_TRUE(path) << path.error().message;
  auto f = draw_trajectory(*world_, *map_, r, FigureStyle{}, "hand");
  ASSERT_TRUE(f);
  const NavGraph& g = world_->graph;
  int checked = 0;
  for (int s = 0; s < g.state_count() && checked < 5; ++s) {
    if (!path->goal[s]) continue;
    const AgentPose p = g.pose(s);
    // Away from the path, the grid dot and the outlines: a cell corner area.
    const float x = p.x(kProtocol) + 0.08f, z = p.z(kProtocol) + 0.08f;
    if (x > 1.6f && x < 2.4f && z > 1.6f && z < 2.6f) continue;
    if (x < 1.2f && z < 1.7f) continue;
    const auto c = pixel_at(*f, x, z);
    EXPECT_GT(c[1], c[0] + 20) << x << "," << z;
    EXPECT_GT(c[1], c[2] + 20) << x << "," << z;
    ++checked;
  }
  EXPECT_GT(checked, 0);
}

TEST_F(TrajectoryFigureTest, SameInputsSamePixels) {
  const EpisodeRecord r = hand_record(*world_);
  auto a = draw_trajectory(*world_, *map_, r, FigureStyle{}, "hand");
  auto m = render_base_map(*world_, 100.0f, "cpu");
  ASSERT_TRUE(m);
  auto b = draw_trajectory(*world_, *m, r, FigureStyle{}, "hand");
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->picture.rgb, b->picture.rgb);
}

TEST_F(TrajectoryFigureTest, EpisodePathReadsPosesAndCollisions) {
  const EpisodeRecord r = hand_record(*world_);
  auto path = episode_path(*world_, r, "hand");
  ASSERT_TRUE(path) << path.error().message;
  EXPECT_EQ(path->poses.size(), 16u);
  EXPECT_EQ(path->actions.size(), 15u);
  EXPECT_EQ(path->collision_steps, std::vector<int>{14});
  EXPECT_EQ(path->optimal, r.optimal);
}

TEST_F(TrajectoryFigureTest, RecordsOfAnotherSceneAreRefused) {
  const EpisodeRecord good = hand_record(*world_);
  EpisodeRecord r = good;
  r.poses[5] = key(2.0f, 2.0f, 90);  // under the shelf: not reachable
  auto a = episode_path(*world_, r, "f.jsonl");
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message.find("f.jsonl"), std::string::npos);
  EXPECT_NE(a.error().message.find("not a reachable state"), std::string::npos);
  r = good;
  r.poses[1] = key(0.5f, 1.5f, 0);  // one MoveAhead cannot go 0.5 m
  auto b = episode_path(*world_, r, "f.jsonl");
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message.find("step 1"), std::string::npos);
  r = good;
  r.optimal += 3;
  auto c = episode_path(*world_, r, "f.jsonl");
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("L*"), std::string::npos);
  r = good;
  r.poses.clear();
  EXPECT_FALSE(episode_path(*world_, r, "f.jsonl"));
}

TEST(FirstDifferingStep, CountsFromOne) {
  EpisodeRecord a, b;
  a.actions = {"MoveAhead", "RotateLeft", "MoveAhead"};
  b.actions = {"MoveAhead", "RotateRight", "MoveAhead"};
  EXPECT_EQ(first_differing_step(a, b), 2);
  b.actions = a.actions;
  EXPECT_EQ(first_differing_step(a, b), 0);
  b.actions = {"MoveAhead", "RotateLeft"};
  EXPECT_EQ(first_differing_step(a, b), 3);
  EXPECT_EQ(first_differing_step(b, a), 3);
  b.actions = {"LookDown"};
  EXPECT_EQ(first_differing_step(a, b), 1);
}

TEST_F(TrajectoryFigureTest, ComparisonMarksTheFirstDifferingStepWithBothViews) {
  const EpisodeRecord a = hand_record(*world_);
  // B parts at step 3: at (0.5, 1.5) it turns right twice (to yaw 270, -x),
  // moves to (0.25, 1.5) and calls Done.
  EpisodeRecord b = a;
  b.agent = "other";
  b.actions.resize(2);
  b.poses.resize(3);
  b.actions.push_back("RotateRight");
  b.poses.push_back(key(0.5f, 1.5f, 315));
  b.actions.push_back("RotateRight");
  b.poses.push_back(key(0.5f, 1.5f, 270));
  b.actions.push_back("MoveAhead");
  b.poses.push_back(key(0.25f, 1.5f, 270));
  b.actions.push_back("Done");
  b.poses.push_back(key(0.25f, 1.5f, 270));
  b.length = int(b.actions.size());
  b.collisions = 0;
  b.success = false;
  EXPECT_EQ(first_differing_step(a, b), 3);
  FigureStyle style;
  style.view_size = 64;
  auto f = draw_comparison(*world_, *map_, a, b, style, "a.jsonl", "b.jsonl");
  ASSERT_TRUE(f) << f.error().message;
  save_for_viewing(f->picture, "hand_comparison.png");
  auto single = draw_trajectory(*world_, *map_, a, style, "a.jsonl");
  ASSERT_TRUE(single);
  EXPECT_GT(f->picture.width, single->picture.width);  // the two views beside the map
  // B's step 5 (0.5, 1.5) -> (0.25, 1.5), navigate, drawn 5 cm offset in B's colour.
  EXPECT_LT(colour_distance(pixel_at(*f, 0.375f + 0.05f, 1.55f), kOtherNavigateColour), 12);
  // A's own path keeps its colours (step 6, outside the ring of the parting pose).
  EXPECT_LT(colour_distance(pixel_at(*f, 0.875f, 1.5f), kNavigateColour), 12);
  // The black ring around the parting pose (0.5, 1.5): radius 1.6 markers
  // (14 px = 0.14 m at 100 px/m), seen south-east of it where no path runs.
  EXPECT_TRUE(colour_near(*f, 0.5f + 0.099f, 1.5f + 0.099f, Colour{0, 0, 0}, 2));
  // Another episode, or another start, is refused.
  EpisodeRecord c = b;
  c.episode_id = "hand_2";
  EXPECT_FALSE(draw_comparison(*world_, *map_, a, c, style, "a.jsonl", "b.jsonl"));
}

TEST(PickEpisodes, RulesAndOrder) {
  std::vector<EpisodeRecord> records(6);
  const char* ids[] = {"e5", "e1", "e3", "e2", "e4", "e0"};
  const int lengths[] = {10, 40, 40, 5, 7, 100};
  const bool success[] = {true, false, true, false, false, true};
  for (int i = 0; i < 6; ++i) {
    records[i].episode_id = ids[i];
    records[i].length = lengths[i];
    records[i].success = success[i];
  }
  auto names = [](const std::vector<const EpisodeRecord*>& v) {
    std::vector<std::string> out;
    for (const auto* r : v) out.push_back(r->episode_id);
    return out;
  };
  EXPECT_EQ(names(pick_episodes(records, EpisodePick::Failures, 2)),
            (std::vector<std::string>{"e1", "e2"}));
  EXPECT_EQ(names(pick_episodes(records, EpisodePick::Successes, 5)),
            (std::vector<std::string>{"e0", "e3", "e5"}));
  EXPECT_EQ(names(pick_episodes(records, EpisodePick::Longest, 3)),
            (std::vector<std::string>{"e0", "e1", "e3"}));
  auto r1 = names(pick_episodes(records, EpisodePick::Random, 6, 1));
  auto r1_again = names(pick_episodes(records, EpisodePick::Random, 6, 1));
  EXPECT_EQ(r1, r1_again);
  auto sorted = r1;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(sorted, (std::vector<std::string>{"e0", "e1", "e2", "e3", "e4", "e5"}));
  // The file's order does not matter.
  std::reverse(records.begin(), records.end());
  EXPECT_EQ(names(pick_episodes(records, EpisodePick::Random, 6, 1)), r1);
  EXPECT_FALSE(parse_episode_pick("worst"));
  EXPECT_TRUE(parse_episode_pick("longest"));
}

Picture solid(int w, int h, Colour c) {
  Picture p;
  p.width = w;
  p.height = h;
  for (int i = 0; i < w * h; ++i) p.rgb.insert(p.rgb.end(), c.begin(), c.end());
  return p;
}

TEST(ContactSheet, TilesInRows) {
  const Colour red{255, 0, 0}, green{0, 255, 0}, blue{0, 0, 255};
  const Picture sheet = contact_sheet(
      {solid(20, 10, red), solid(20, 10, green), solid(20, 10, blue)}, 2, false, 100.0f);
  int counts[3] = {0, 0, 0};
  for (int y = 0; y < sheet.height; ++y)
    for (int x = 0; x < sheet.width; ++x) {
      const auto c = sheet.at(x, y);
      counts[0] += c == red;
      counts[1] += c == green;
      counts[2] += c == blue;
    }
  EXPECT_EQ(counts[0], 200);
  EXPECT_EQ(counts[1], 200);
  EXPECT_EQ(counts[2], 200);
  EXPECT_GT(sheet.width, 40);   // two columns
  EXPECT_GT(sheet.height, 20);  // two rows
  EXPECT_LT(sheet.height, 60);
}

TEST(WritePicturePng, RoundTripsRgbAndFailsCleanly) {
  const fs::path dir = fs::temp_directory_path() / "datnav_test_figure_png";
  fs::remove_all(dir);
  fs::create_directories(dir);
  Picture p = solid(3, 2, Colour{10, 20, 30});
  ASSERT_TRUE(write_picture_png((dir / "p.png").string(), p));
  const cv::Mat bgr = cv::imread((dir / "p.png").string(), cv::IMREAD_COLOR);
  ASSERT_EQ(bgr.cols, 3);
  ASSERT_EQ(bgr.rows, 2);
  EXPECT_EQ(bgr.at<cv::Vec3b>(1, 2), cv::Vec3b(30, 20, 10));  // OpenCV reads BGR
  auto missing = write_picture_png((dir / "no" / "p.png").string(), p);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("no/p.png"), std::string::npos);
  EXPECT_FALSE(write_picture_png((dir / "p.jpg").string(), p));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace datnav
