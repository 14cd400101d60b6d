#include "datnav/nav/nav_graph.h"

#include <gtest/gtest.h>

#include <map>
#include <queue>
#include <set>

#include "datnav/nav/world.h"
#include "hand_room.h"
#include "test_files.h"

namespace datnav {
namespace {

using testing::hand_room_footprints;

class NavGraphTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto world = make_world(testing::make_hand_room());
    ASSERT_TRUE(world.ok()) << world.error().message;
    world_ = std::move(world).value();
  }
  int state(float x, float z, int rotation, int horizon) const {
    AgentPose p;
    p.ix = static_cast<int>(std::lround(x / 0.25f));
    p.iz = static_cast<int>(std::lround(z / 0.25f));
    p.rotation = rotation;
    p.horizon = horizon;
    const int s = world_->graph.state_of(p);
    EXPECT_GE(s, 0) << x << "," << z;
    return s;
  }
  std::vector<std::uint8_t> only(int s) const {
    std::vector<std::uint8_t> goal(world_->graph.state_count(), 0);
    goal[s] = 1;
    return goal;
  }
  std::unique_ptr<World> world_;
};

// PhysicsWorld keeps capsule sweep results, so a second flood fill on the same
// world (survey_floor() after NavGraph::build(), as scene-info does) answers
// from them: the graph must be the one a fresh world gives, move for move.
TEST_F(NavGraphTest, AGraphBuiltAgainIsTheSame) {
  ASSERT_TRUE(survey_floor(world_->physics, world_->protocol).ok());
  auto again = NavGraph::build(world_->physics, world_->protocol, world_->scene->agent_start);
  ASSERT_TRUE(again.ok()) << again.error().message;
  const NavGraph& first = world_->graph;
  ASSERT_EQ(again->state_count(), first.state_count());
  for (int p = 0; p < first.position_count(); ++p) {
    EXPECT_EQ(again->position(p).ix, first.position(p).ix);
    EXPECT_EQ(again->position(p).iz, first.position(p).iz);
    EXPECT_EQ(again->position(p).floor_y, first.position(p).floor_y);
  }
  for (int s = 0; s < first.state_count(); ++s)
    ASSERT_EQ(again->next(s, Action::MoveAhead), first.next(s, Action::MoveAhead)) << s;
}

// Independent model of the hand room: a cell is free when its centre is at
// least 0.2 m from every footprint and the walls; a move is free when the
// densely sampled segment keeps 0.2 m from every footprint.
bool free_cell(float x, float z) {
  if (x < 0.2f || z < 0.2f || x > 3.8f || z > 3.8f) return false;
  for (const auto& r : hand_room_footprints()) {
    if (r.distance(x, z) < 0.2f) return false;
  }
  return true;
}
bool free_move(float x0, float z0, float x1, float z1) {
  if (!free_cell(x0, z0) || !free_cell(x1, z1)) return false;
  for (int k = 0; k <= 400; ++k) {
    const float t = k / 400.0f;
    const float x = x0 + t * (x1 - x0), z = z0 + t * (z1 - z0);
    for (const auto& r : hand_room_footprints()) {
      if (r.distance(x, z) < 0.2f) return false;
    }
  }
  return true;
}

TEST_F(NavGraphTest, ReachablePositionsMatchTheHandCount) {
  EXPECT_EQ(world_->graph.position_count(), 213);  // 225 - 9 (box) - 3 (can), see hand_room.h
  EXPECT_EQ(world_->graph.state_count(), 213 * 16);
  int model_count = 0;
  for (int ix = 0; ix <= 16; ++ix) {
    for (int iz = 0; iz <= 16; ++iz) {
      const bool expected = free_cell(ix * 0.25f, iz * 0.25f);
      model_count += expected;
      EXPECT_EQ(world_->graph.position_index(ix, iz) >= 0, expected)
          << ix * 0.25f << "," << iz * 0.25f;
    }
  }
  EXPECT_EQ(model_count, 213);
}

TEST_F(NavGraphTest, EveryMoveAgreesWithTheIndependentModel) {
  const NavGraph& g = world_->graph;
  int blocked_diagonals = 0;
  for (int p = 0; p < g.position_count(); ++p) {
    const GridPosition& from = g.position(p);
    for (int h = 0; h < 8; ++h) {
      const Eigen::Vector2i d = heading_step(h * 45);
      const float x0 = from.ix * 0.25f, z0 = from.iz * 0.25f;
      const float x1 = x0 + d.x() * 0.25f, z1 = z0 + d.y() * 0.25f;
      const bool expected = free_move(x0, z0, x1, z1);
      EXPECT_EQ(g.move_target(p, h) >= 0, expected) << x0 << "," << z0 << " heading " << h * 45;
      if (expected) {
        EXPECT_EQ(g.move_target(p, h), g.position_index(from.ix + d.x(), from.iz + d.y()));
      }
      if (!expected && free_cell(x1, z1)) ++blocked_diagonals;
    }
  }
  // Corner clips: diagonal moves between two free cells that graze a footprint corner.
  EXPECT_GT(blocked_diagonals, 0);
}

TEST_F(NavGraphTest, ShortestPathsWorkedOutByHand) {
  const NavGraph& g = world_->graph;
  // 8 MoveAheads up x = 1.0 (0.75 m clear of the box), then Done.
  auto a = shortest_path(g, state(1.0f, 1.0f, 0, 0), only(state(1.0f, 3.0f, 0, 0)));
  ASSERT_TRUE(a.found);
  EXPECT_EQ(a.optimal_actions, 9);
  EXPECT_NEAR(a.length_m, 2.0, 1e-9);
  EXPECT_EQ(a.actions.back(), Action::Done);
  EXPECT_EQ(std::count(a.actions.begin(), a.actions.end(), Action::MoveAhead), 8);
  // Turning around: four 45-degree rotations.
  auto b = shortest_path(g, state(1.0f, 1.0f, 0, 0), only(state(1.0f, 1.0f, 180, 0)));
  EXPECT_EQ(b.optimal_actions, 5);
  EXPECT_NEAR(b.length_m, 0.0, 1e-12);
  // One LookDown.
  auto c = shortest_path(g, state(1.0f, 1.0f, 0, 0), only(state(1.0f, 1.0f, 0, 30)));
  EXPECT_EQ(c.optimal_actions, 2);
  EXPECT_EQ(c.actions[0], Action::LookDown);
  // Four diagonal moves: 4 * 0.25 * sqrt(2) m.
  auto d = shortest_path(g, state(0.5f, 0.5f, 45, 0), only(state(1.5f, 1.5f, 45, 0)));
  EXPECT_EQ(d.optimal_actions, 5);
  EXPECT_NEAR(d.length_m, std::sqrt(2.0), 1e-6);
  // Already there: just Done.
  auto e = shortest_path(g, state(1.0f, 1.0f, 0, 0), only(state(1.0f, 1.0f, 0, 0)));
  EXPECT_EQ(e.optimal_actions, 1);
  // RotateRight once: yaw 315.
  auto f = shortest_path(g, state(1.0f, 1.0f, 0, 0), only(state(1.0f, 1.0f, 315, 0)));
  ASSERT_EQ(f.optimal_actions, 2);
  EXPECT_EQ(f.actions[0], Action::RotateRight);
}

// Reference BFS over the independent model (states as tuples), for all-pairs checks.
std::map<std::tuple<int, int, int, int>, int> reference_distances(
    std::tuple<int, int, int, int> goal) {
  // Reverse search is awkward on tuples; run forward BFS from every state lazily instead:
  // here we only need distances *to* one goal, so search backwards with inverse actions.
  std::map<std::tuple<int, int, int, int>, int> dist;
  std::queue<std::tuple<int, int, int, int>> q;
  dist[goal] = 0;
  q.push(goal);
  while (!q.empty()) {
    auto [ix, iz, r, h] = q.front();
    q.pop();
    const int d = dist[{ix, iz, r, h}];
    std::vector<std::tuple<int, int, int, int>> preds;
    preds.emplace_back(ix, iz, (r + 1) % 8, h);    // RotateRight from r+1 reaches r
    preds.emplace_back(ix, iz, (r + 7) % 8, h);    // RotateLeft from r-1 reaches r
    if (h == 1) preds.emplace_back(ix, iz, r, 0);  // LookDown
    if (h == 0) preds.emplace_back(ix, iz, r, 1);  // LookUp
    const Eigen::Vector2i s = heading_step(r * 45);
    const int px = ix - s.x(), pz = iz - s.y();
    if (free_move(px * 0.25f, pz * 0.25f, ix * 0.25f, iz * 0.25f)) preds.emplace_back(px, pz, r, h);
    for (const auto& p : preds) {
      if (!dist.count(p)) {
        dist[p] = d + 1;
        q.push(p);
      }
    }
  }
  return dist;
}

TEST_F(NavGraphTest, AllDistancesAgreeWithAnIndependentBfs) {
  const NavGraph& g = world_->graph;
  for (auto goal_pose :
       {std::make_tuple(10, 11, 4, 1), std::make_tuple(8, 11, 0, 0), std::make_tuple(1, 1, 6, 0)}) {
    const auto [gx, gz, gr, gh] = goal_pose;
    AgentPose p;
    p.ix = gx;
    p.iz = gz;
    p.rotation = gr * 45;
    p.horizon = gh * 30;
    const int goal = g.state_of(p);
    ASSERT_GE(goal, 0);
    const auto distance = distances_to_goal(g, only(goal));
    const auto expected = reference_distances(goal_pose);
    int checked = 0;
    for (int s = 0; s < g.state_count(); ++s) {
      const AgentPose q = g.pose(s);
      const auto key = std::make_tuple(q.ix, q.iz, q.rotation / 45, q.horizon / 30);
      ASSERT_TRUE(expected.count(key)) << state_key(q, g.config());
      ASSERT_EQ(distance[s], expected.at(key)) << state_key(q, g.config());
      ++checked;
    }
    EXPECT_EQ(checked, 213 * 16);
    // BFS path length equals the distance (+1 for Done) from a far corner.
    AgentPose far;
    far.ix = 15;
    far.iz = 15;
    const int start = g.state_of(far);
    auto path = shortest_path(g, start, only(goal));
    ASSERT_TRUE(path.found);
    EXPECT_EQ(path.optimal_actions, distance[start] + 1);
    // Replaying the actions through the graph lands on the goal.
    int s = start;
    for (Action a : path.actions) s = g.next(s, a);
    EXPECT_EQ(s, goal);
  }
}

TEST_F(NavGraphTest, StartInsideAnObstacleIsAnError) {
  WorldOptions options;
  options.start = Eigen::Vector2f(2.0f, 2.0f);
  auto world = make_world(testing::make_hand_room(), options);
  ASSERT_FALSE(world.ok());
  EXPECT_NE(world.error().message.find("hand room"), std::string::npos) << world.error().message;
  EXPECT_NE(world.error().message.find("inside an obstacle"), std::string::npos)
      << world.error().message;
}

TEST_F(NavGraphTest, WithoutAStartTheLargestRegionIsFound) {
  Scene scene = testing::make_hand_room();
  scene.agent_start.reset();
  auto world = make_world(std::move(scene));
  ASSERT_TRUE(world.ok());
  EXPECT_EQ((*world)->graph.position_count(), 213);
}

TEST(NavGraphReal, SimpleRoomFloorIsFoundAndTheTableWalkedAround) {
  WorldOptions options;
  options.load.up = UpAxis::Z;
  auto world = open_world(testing::shared_asset("simple_room.glb"), options);
  ASSERT_TRUE(world.ok()) << world.error().message;
  const NavGraph& g = (*world)->graph;
  EXPECT_GT(g.position_count(), 500);  // a ~10 x 10 m floor: well over 1000 cells minus the table
  // The floor (0.145 m above the file's z = 0) is moved to y = 0 on load.
  for (int p = 0; p < g.position_count(); ++p) ASSERT_NEAR(g.position(p).floor_y, 0.0f, 1e-3f);
  EXPECT_NEAR((*world)->scene->bounds.min().y(), -0.206f, 0.005f);
  // The table: the largest hole in the reachable grid; cells on all four sides of it are reachable.
  int min_ix = 1 << 20, max_ix = -(1 << 20), min_iz = 1 << 20, max_iz = -(1 << 20);
  for (int p = 0; p < g.position_count(); ++p) {
    min_ix = std::min(min_ix, g.position(p).ix);
    max_ix = std::max(max_ix, g.position(p).ix);
    min_iz = std::min(min_iz, g.position(p).iz);
    max_iz = std::max(max_iz, g.position(p).iz);
  }
  std::vector<std::pair<int, int>> holes;
  for (int ix = min_ix + 1; ix < max_ix; ++ix) {
    for (int iz = min_iz + 1; iz < max_iz; ++iz) {
      if (g.position_index(ix, iz) < 0) holes.emplace_back(ix, iz);
    }
  }
  ASSERT_FALSE(holes.empty()) << "the table left no hole in the grid";
  int hx0 = 1 << 20, hx1 = -(1 << 20), hz0 = 1 << 20, hz1 = -(1 << 20);
  for (auto [ix, iz] : holes) {
    hx0 = std::min(hx0, ix), hx1 = std::max(hx1, ix), hz0 = std::min(hz0, iz),
    hz1 = std::max(hz1, iz);
  }
  const int cx = (hx0 + hx1) / 2, cz = (hz0 + hz1) / 2;
  EXPECT_GE(g.position_index(hx0 - 1, cz), 0);
  EXPECT_GE(g.position_index(hx1 + 1, cz), 0);
  EXPECT_GE(g.position_index(cx, hz0 - 1), 0);
  EXPECT_GE(g.position_index(cx, hz1 + 1), 0);
}

// A house of two rooms under a roof on a large terrain, built in code, every
// number worked out by hand (capsule radius 0.2 m: a 0.25 m grid cell is free
// when its centre is at least 0.2 m from every wall's footprint).
//   Terrain: top at y = 0, x in [-6.1, 14.1], z in [-8.1, 12.1]: cells x, z in
//     -6.0..14.0 and -8.0..12.0, 81 x 81 = 6561.
//   Walls 2.5 m high standing on the terrain; outer walls 0.1 m thick around
//     x in [0, 7.25], z in [0, 4]; a partition x in [4, 4.25] with a doorway
//     z in [1.5, 2.5]; roof slab y in [2.5, 2.6] over the footprint
//     x in [-0.1, 7.35], z in [-0.1, 4.1].
//   Room A (x, z in [0, 4]): cells 0.25..3.75 in x and z, 15 x 15 = 225.
//   Room B (x in [4.25, 7.25]): x 4.5..7.0 (11) x z 0.25..3.75 (15) = 165.
//   Doorway: x in {4.0, 4.25} x z in {1.75, 2.0, 2.25} = 6.
//   Indoor floor: 225 + 165 + 6 = 396 cells = 24.75 m^2, all under the roof.
//   Terrain outside: the footprint blocks x in -0.25..7.5 (32) x z in
//     -0.25..4.25 (19) = 608 cells except its 4 corner cells (0.212 m from the
//     footprint's corners): 6561 - 604 = 5957 cells = 372.3125 m^2.
//   Roof top (y 2.6): x 0..7.25 (30) x z 0..4.0 (17) = 510 cells = 31.875 m^2,
//     396 of them over the indoor floor: an upper level, open to the sky.
// With `closed_door`, a panel x in [4.1, 4.15], z in [1.5, 2.5], 2 m high
// fills the doorway: the doorway's 6 cells are blocked (0.1 m from the
// panel) and the rooms are regions of 225 (14.0625 m^2) and 165 (10.3125 m^2).
Scene make_house_on_terrain(bool closed_door) {
  Scene scene;
  scene.name = "house";
  scene.source = "<house on terrain>";
  scene.materials.push_back(Material{});
  auto architecture = [&](Eigen::Vector3f min, Eigen::Vector3f max) {
    scene.models.push_back(make_box_model(max - min, (min + max) / 2, 0));
    ArchitecturePiece piece;
    piece.model = static_cast<int>(scene.models.size()) - 1;
    scene.architecture.push_back(piece);
  };
  architecture({-6.1f, -0.2f, -8.1f}, {14.1f, 0.0f, 12.1f});  // terrain
  architecture({-0.1f, 0.0f, -0.1f}, {0.0f, 2.5f, 4.1f});     // west wall
  architecture({7.25f, 0.0f, -0.1f}, {7.35f, 2.5f, 4.1f});    // east wall
  architecture({0.0f, 0.0f, -0.1f}, {7.25f, 2.5f, 0.0f});     // south wall
  architecture({0.0f, 0.0f, 4.0f}, {7.25f, 2.5f, 4.1f});      // north wall
  architecture({4.0f, 0.0f, 0.0f}, {4.25f, 2.5f, 1.5f});      // partition, south of the doorway
  architecture({4.0f, 0.0f, 2.5f}, {4.25f, 2.5f, 4.0f});      // partition, north of it
  architecture({-0.1f, 2.5f, -0.1f}, {7.35f, 2.6f, 4.1f});    // roof slab
  if (closed_door) architecture({4.1f, 0.0f, 1.5f}, {4.15f, 2.0f, 2.5f});
  scene.compute_bounds();
  return scene;
}

struct HouseWorld {
  PhysicsWorld physics;
  ProtocolConfig config;
};

HouseWorld house_physics(bool closed_door) {
  ProtocolConfig config;
  auto physics = PhysicsWorld::build(make_house_on_terrain(closed_door), config.body);
  EXPECT_TRUE(physics.ok()) << physics.error().message;
  return {std::move(physics).value(), config};
}

TEST(NavGraphHouse, TheIndoorFloorIsChosenOverTheLargerTerrain) {
  auto house = house_physics(false);
  auto graph = NavGraph::build(house.physics, house.config);
  ASSERT_TRUE(graph.ok()) << graph.error().message;
  EXPECT_EQ(graph->position_count(), 396);
  // Every chosen cell lies inside the house: x in (0, 7.25), z in (0, 4).
  for (int p = 0; p < graph->position_count(); ++p) {
    const GridPosition& cell = graph->position(p);
    ASSERT_GT(cell.ix, 0);
    ASSERT_LT(cell.ix, 29);
    ASSERT_GT(cell.iz, 0);
    ASSERT_LT(cell.iz, 16);
  }
  // The terrain is the larger region: "largest region of the lowest level"
  // alone would have chosen it (a start outside fills it).
  auto terrain = NavGraph::build(house.physics, house.config, Eigen::Vector2f(-3.0f, -3.0f));
  ASSERT_TRUE(terrain.ok()) << terrain.error().message;
  EXPECT_EQ(terrain->position_count(), 5957);
}

TEST(NavGraphHouse, TheSurveyListsEveryRegionWithHandComputedAreas) {
  auto house = house_physics(false);
  auto survey = survey_floor(house.physics, house.config);
  ASSERT_TRUE(survey.ok()) << survey.error().message;
  ASSERT_EQ(survey->regions.size(), 3u);
  const FloorRegion& indoor = survey->regions[0];
  const FloorRegion& terrain = survey->regions[1];
  const FloorRegion& roof = survey->regions[2];
  EXPECT_EQ(indoor.cells, 396);
  EXPECT_DOUBLE_EQ(indoor.area_m2, 24.75);
  EXPECT_NEAR(indoor.level_y, 0.0f, 1e-4f);
  EXPECT_TRUE(indoor.indoor);
  EXPECT_FLOAT_EQ(indoor.covered, 1.0f);
  EXPECT_FALSE(indoor.upper);
  EXPECT_EQ(terrain.cells, 5957);
  EXPECT_DOUBLE_EQ(terrain.area_m2, 372.3125);
  EXPECT_NEAR(terrain.level_y, 0.0f, 1e-4f);
  EXPECT_FALSE(terrain.indoor);
  EXPECT_FLOAT_EQ(terrain.covered, 0.0f);
  EXPECT_FALSE(terrain.upper);
  EXPECT_EQ(roof.cells, 510);
  EXPECT_DOUBLE_EQ(roof.area_m2, 31.875);
  EXPECT_NEAR(roof.level_y, 2.6f, 1e-4f);
  EXPECT_FALSE(roof.indoor);
  EXPECT_TRUE(roof.upper);
  EXPECT_FALSE(roof.start.has_value()) << "the roof lies wholly over the house's floor";
  // Each start fills exactly its own region.
  for (const FloorRegion* region : {&indoor, &terrain}) {
    ASSERT_TRUE(region->start.has_value());
    auto graph = NavGraph::build(house.physics, house.config, *region->start);
    ASSERT_TRUE(graph.ok()) << graph.error().message;
    EXPECT_EQ(graph->position_count(), region->cells);
    const int p = graph->position_index(static_cast<int>(std::lround(region->start->x() / 0.25f)),
                                        static_cast<int>(std::lround(region->start->y() / 0.25f)));
    ASSERT_GE(p, 0);
    for (int h = 0; h < 8; ++h) EXPECT_GE(graph->move_target(p, h), 0) << "a central start";
  }
}

TEST(NavGraphHouse, AClosedDoorSplitsTheFloorAndTheLargerRoomIsChosen) {
  auto house = house_physics(true);
  auto survey = survey_floor(house.physics, house.config);
  ASSERT_TRUE(survey.ok()) << survey.error().message;
  ASSERT_EQ(survey->regions.size(), 4u);
  EXPECT_EQ(survey->regions[0].cells, 225);
  EXPECT_DOUBLE_EQ(survey->regions[0].area_m2, 14.0625);
  EXPECT_TRUE(survey->regions[0].indoor);
  EXPECT_EQ(survey->regions[1].cells, 165);
  EXPECT_DOUBLE_EQ(survey->regions[1].area_m2, 10.3125);
  EXPECT_TRUE(survey->regions[1].indoor);
  EXPECT_EQ(survey->regions[2].cells, 5957);
  EXPECT_FALSE(survey->regions[2].indoor);
  EXPECT_EQ(survey->regions[3].cells, 510);
  EXPECT_TRUE(survey->regions[3].upper);
  auto graph = NavGraph::build(house.physics, house.config);
  ASSERT_TRUE(graph.ok()) << graph.error().message;
  EXPECT_EQ(graph->position_count(), 225);
  EXPECT_GE(graph->position_index(4, 4), 0) << "room A (x < 4) is the larger room";
  // Room B is chosen with its start.
  ASSERT_TRUE(survey->regions[1].start.has_value());
  const Eigen::Vector2f b = *survey->regions[1].start;
  EXPECT_GT(b.x(), 4.25f);
  auto room_b = NavGraph::build(house.physics, house.config, b);
  ASSERT_TRUE(room_b.ok()) << room_b.error().message;
  EXPECT_EQ(room_b->position_count(), 165);
}

TEST(NavGraphHouse, ARoomWithoutRoofOrTerrainKeepsItsRegion) {
  // The hand room has no ceiling: its one region is outdoor and still chosen.
  ProtocolConfig config;
  Scene scene = testing::make_hand_room();
  auto physics = PhysicsWorld::build(scene, config.body);
  ASSERT_TRUE(physics.ok()) << physics.error().message;
  auto survey = survey_floor(*physics, config);
  ASSERT_TRUE(survey.ok()) << survey.error().message;
  ASSERT_FALSE(survey->regions.empty());
  EXPECT_EQ(survey->regions[0].cells, 213);
  EXPECT_FALSE(survey->regions[0].indoor);
}

}  // namespace
}  // namespace datnav
