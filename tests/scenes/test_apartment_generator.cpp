#include "datnav/scenes/apartment_generator.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "datnav/assets/scene_loader.h"
#include "datnav/base/categories.h"
#include "datnav/nav/motion.h"
#include "datnav/nav/physics.h"
#include "datnav/nav/world.h"
#include "datnav/scenes/sh3d_catalog.h"
#include "datnav/scenes/shell_textures.h"

namespace datnav::scenes {
namespace {

namespace fs = std::filesystem;
using V = Eigen::Vector3f;

fs::path temp_dir(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("datnav_apt_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// One apartment per floorplan, generated once for the whole suite.
class Apartments : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    pack_ = make_builtin_pack().release();
    for (int floorplan : {1, 2, 77}) {
      ApartmentConfig c;
      c.floorplan = floorplan;
      auto apartment = generate_apartment(*pack_, c);
      ASSERT_TRUE(apartment) << apartment.error().message;
      apartments_.push_back(std::move(apartment).value());
    }
  }
  static void TearDownTestSuite() {
    apartments_.clear();
    delete pack_;
    pack_ = nullptr;
  }
  static AssetPack* pack_;
  static std::deque<GeneratedApartment> apartments_;
};
AssetPack* Apartments::pack_ = nullptr;
std::deque<GeneratedApartment> Apartments::apartments_;

TEST(ApartmentFloorplans, SplitAndNames) {
  int counts[3] = {0, 0, 0};
  for (int f = 1; f <= kApartmentFloorplans; ++f) {
    const auto split = apartment_split(f);
    counts[split == "train" ? 0 : split == "val" ? 1 : 2]++;
  }
  EXPECT_EQ(counts[0], 60);
  EXPECT_EQ(counts[1], 15);
  EXPECT_EQ(counts[2], 14);
  EXPECT_EQ(apartment_split(60), "train");
  EXPECT_EQ(apartment_split(61), "val");
  EXPECT_EQ(apartment_split(76), "test");
  EXPECT_EQ(apartment_folder_name(7), "apartment_07");
}

TEST(ApartmentGenerator, OutOfRangeFloorplanFails) {
  auto pack = make_builtin_pack();
  for (int f : {0, 90}) {
    ApartmentConfig c;
    c.floorplan = f;
    auto a = generate_apartment(*pack, c);
    ASSERT_FALSE(a);
    EXPECT_NE(a.error().message.find("floorplan must be in 1-89"), std::string::npos);
  }
}

TEST_F(Apartments, RoomsOfEveryRequiredKind) {
  for (const auto& a : apartments_) {
    SCOPED_TRACE(a.scene.name);
    EXPECT_GE(a.rooms.size(), 5u);
    EXPECT_LE(a.rooms.size(), 8u);
    std::map<ApartmentRoomKind, int> kinds;
    for (const auto& r : a.rooms) ++kinds[r.kind];
    for (auto k :
         {ApartmentRoomKind::Kitchen, ApartmentRoomKind::LivingRoom, ApartmentRoomKind::Bedroom,
          ApartmentRoomKind::Bathroom, ApartmentRoomKind::Hallway})
      EXPECT_GE(kinds[k], 1) << apartment_room_kind_name(k);
    // Every target of each furnished room is there and visible from inside it.
    for (const auto& r : a.rooms) {
      if (r.kind == ApartmentRoomKind::Hallway) continue;
      EXPECT_FALSE(r.targets.empty());
      for (const auto& t : r.targets) EXPECT_GT(t.states_seeing, 0) << t.category;
    }
    // Object ids are unique across the rooms.
    std::set<std::string> ids;
    for (const auto& o : a.scene.objects) EXPECT_TRUE(ids.insert(o.id).second) << o.id;
  }
}

// Every RoboTHOR target (the apartments' target set) is in every apartment
// and visible from a reachable state of the whole apartment, by the
// simulator's own summary; the generator's record agrees.
TEST_F(Apartments, EveryRobothorTargetPresentAndVisible) {
  for (const auto& a : apartments_) {
    SCOPED_TRACE(a.scene.name);
    auto world = make_world(a.scene, WorldOptions{});
    ASSERT_TRUE(world) << world.error().message;
    const SceneSummary summary = summarize(**world);
    EXPECT_EQ(summary.target_set, "robothor");
    EXPECT_TRUE(summary.missing_targets.empty());
    std::map<std::string, CategorySummary> by_category;
    for (const auto& c : summary.categories) by_category[c.category] = c;
    ASSERT_EQ(a.targets.size(), robothor_target_set().categories.size());
    for (std::size_t i = 0; i < a.targets.size(); ++i) {
      const std::string category(robothor_target_set().categories[i]);
      const CategorySummary& c = by_category[category];
      EXPECT_TRUE(c.is_target) << category;
      EXPECT_GE(c.instances, 1) << category;
      EXPECT_GT(c.states_seeing, 0) << category;
      EXPECT_EQ(a.targets[i].category, category);
      EXPECT_EQ(a.targets[i].instances, c.instances) << category;
      EXPECT_EQ(a.targets[i].states_seeing, c.states_seeing) << category;
    }
    // Where they are: the small ones on a receptacle, balls and bats on the floor.
    for (const auto& o : a.scene.objects) {
      if (o.category == "Apple" || o.category == "SprayBottle" || o.category == "Vase") {
        EXPECT_GE(o.parent, 0) << o.id;
        EXPECT_GT(o.world_bounds.min().y(), 0.3f) << o.id;
      }
      if (o.category == "BasketBall" || o.category == "BaseballBat") {
        EXPECT_LT(o.world_bounds.min().y(), 0.01f) << o.id;
      }
    }
  }
}

// Every room, the hallway too, has its own textured floor and walls (uvs in
// world metres), styles recorded per room; textures off gives plain shells
// and the same layout.
TEST(ApartmentGenerator, TexturedRoomsAndTheSameLayoutWithoutTextures) {
  auto pack = make_builtin_pack();
  ApartmentConfig c;
  c.floorplan = 3;
  auto textured = generate_apartment(*pack, c);
  ASSERT_TRUE(textured) << textured.error().message;
  std::set<std::string> styles;
  for (const auto& r : textured->rooms) {
    EXPECT_FALSE(r.floor_style.empty()) << apartment_room_kind_name(r.kind);
    EXPECT_FALSE(r.wall_style.empty()) << apartment_room_kind_name(r.kind);
    styles.insert(r.floor_style + "/" + r.wall_style);
  }
  EXPECT_GE(styles.size(), 2u) << "rooms differ";
  // Shell pieces: every floor and wall piece textured, ceilings plain.
  std::set<int> shell_textures;
  int floors = 0, walls = 0;
  for (const auto& piece : textured->scene.architecture) {
    const Model& m = textured->scene.models[static_cast<std::size_t>(piece.model)];
    const bool ceiling = m.source.find("_ceiling") != std::string::npos;
    for (const auto& part : m.parts) {
      const Material& mat = textured->scene.materials[static_cast<std::size_t>(part.material)];
      if (ceiling) {
        EXPECT_LT(mat.texture, 0) << m.source;
        continue;
      }
      ASSERT_GE(mat.texture, 0) << m.source;
      EXPECT_EQ(part.uvs.size(), part.positions.size()) << m.source;
      EXPECT_EQ(textured->scene.textures[static_cast<std::size_t>(mat.texture)].width,
                kShellTextureSide);
      shell_textures.insert(mat.texture);
      floors += m.source.find("_floor") != std::string::npos;
      walls += m.source.find("_wall") != std::string::npos;
    }
  }
  EXPECT_EQ(floors, static_cast<int>(textured->rooms.size()));
  EXPECT_EQ(walls, static_cast<int>(textured->rooms.size())) << "one wall model a room";
  EXPECT_EQ(shell_textures.size(), 2 * textured->rooms.size()) << "a floor and a wall each";
  c.textures = false;
  auto plain = generate_apartment(*pack, c);
  ASSERT_TRUE(plain) << plain.error().message;
  EXPECT_TRUE(plain->scene.textures.empty());
  for (const auto& r : plain->rooms) EXPECT_EQ(r.floor_style, "");
  ASSERT_EQ(plain->scene.objects.size(), textured->scene.objects.size());
  for (std::size_t i = 0; i < plain->scene.objects.size(); ++i) {
    EXPECT_EQ(plain->scene.objects[i].id, textured->scene.objects[i].id);
    EXPECT_TRUE(
        plain->scene.objects[i].transform.isApprox(textured->scene.objects[i].transform, 1e-5f));
  }
}

// With the Sweet Home 3D pack: the 13 targets (11 of them real models) are
// there and seen, and the textured shells are written and load back.
TEST(ApartmentGenerator, Sh3dApartmentHoldsEveryRobothorTarget) {
  if (sh3d_archives().empty()) GTEST_SKIP() << "sweethome3d-furniture is not installed";
  auto pack = make_sh3d_pack(kSh3dFurnitureDir);
  ASSERT_TRUE(pack) << pack.error().message;
  ApartmentConfig c;
  c.floorplan = 61;
  auto a = generate_apartment(**pack, c);
  ASSERT_TRUE(a) << a.error().message;
  ASSERT_EQ(a->targets.size(), 13u);
  for (const auto& t : a->targets) EXPECT_GT(t.states_seeing, 0) << t.category;
  std::set<std::string> real;
  for (std::size_t i = 0; i < a->scene.objects.size(); ++i) {
    const std::string& category = a->scene.objects[i].category;
    if (robothor_target_set().contains(category) &&
        a->object_source[i].find("sweethome3d-furniture") == 0)
      real.insert(category);
  }
  EXPECT_GE(real.size(), 11u) << "all but Apple and BaseballBat";
  EXPECT_FALSE(real.count("Apple") || real.count("BaseballBat"));
  const fs::path dir = temp_dir("sh3d");
  auto written = write_apartment(*a, dir.string());
  ASSERT_TRUE(written) << written.error().message;
  auto world = open_world(*written);
  ASSERT_TRUE(world) << world.error().message;
  EXPECT_TRUE(summarize(**world).missing_targets.empty());
  EXPECT_GE((*world)->scene->textures.size(), 2 * a->rooms.size());
  fs::remove_all(dir);
}

// The wall between two rooms, probed with the agent's own capsule and
// MoveAhead: open across the doorway, closed beside it.
TEST_F(Apartments, DoorwaysPassableWallsElsewhereNot) {
  ProtocolConfig protocol;
  const float g = protocol.grid_size;
  for (const auto& a : apartments_) {
    SCOPED_TRACE(a.scene.name);
    auto physics = PhysicsWorld::build(a.scene, protocol.body);
    ASSERT_TRUE(physics) << physics.error().message;
    ASSERT_FALSE(a.doorways.empty());
    for (const auto& d : a.doorways) {
      const FloorRect& o = d.opening;
      const bool along_x = o.x1 - o.x0 > o.z1 - o.z0;  // the wall runs along x
      const float width = along_x ? o.x1 - o.x0 : o.z1 - o.z0;
      EXPECT_GE(width, 2 * protocol.body.radius + 0.3f);
      // Grid lines through the opening: each crosses the wall.
      const float lo = along_x ? o.x0 : o.z0, hi = along_x ? o.x1 : o.z1;
      const float across0 = along_x ? o.z0 : o.x0, across1 = along_x ? o.z1 : o.x1;
      const int first = static_cast<int>(std::ceil(lo / g + 1e-3f));
      const int last = static_cast<int>(std::floor(hi / g - 1e-3f));
      ASSERT_LE(first, last);
      const int before = static_cast<int>(std::lround(across0 / g)) - 1;  // one cell in front
      const int after = static_cast<int>(std::lround(across1 / g)) + 1;   // one behind
      int passable = 0;
      for (int line = first; line <= last; ++line) {
        AgentPose pose;
        pose.ix = along_x ? line : before;
        pose.iz = along_x ? before : line;
        pose.rotation = along_x ? 0 : 90;  // towards +z or +x
        bool through = true;
        for (int k = before; k < after; ++k) {
          const auto moved = try_move_ahead(*physics, protocol, pose);
          if (!moved) {
            through = false;
            break;
          }
          pose = *moved;
        }
        // The line at the middle of the opening must pass.
        if (line == (first + last + 1) / 2) {
          EXPECT_TRUE(through) << "middle line " << line;
        }
        passable += through;
      }
      EXPECT_GE(passable, 1);
      // Beside the opening, 0.5 m past either jamb, the same walk is blocked
      // (where that spot is still in front of this wall, inside a room).
      for (float beside : {lo - 0.5f, hi + 0.5f}) {
        const int line = static_cast<int>(std::lround(beside / g));
        const float lx = along_x ? line * g : before * g, lz = along_x ? before * g : line * g;
        bool inside = false;
        for (const auto& r : a.rooms) inside = inside || r.interior.contains(lx, lz);
        if (!inside) continue;
        bool on_other_door = false;
        for (const auto& other : a.doorways) {
          const FloorRect& q = other.opening;
          const float px = along_x ? line * g : (across0 + across1) / 2;
          const float pz = along_x ? (across0 + across1) / 2 : line * g;
          on_other_door = on_other_door || (px >= q.x0 - 0.3f && px <= q.x1 + 0.3f &&
                                            pz >= q.z0 - 0.3f && pz <= q.z1 + 0.3f);
        }
        if (on_other_door) continue;
        AgentPose pose;
        pose.ix = along_x ? line : before;
        pose.iz = along_x ? before : line;
        pose.rotation = along_x ? 0 : 90;
        bool through = true;
        for (int k = before; k < after && through; ++k) {
          const auto moved = try_move_ahead(*physics, protocol, pose);
          through = moved.has_value();
          if (moved) pose = *moved;
        }
        EXPECT_FALSE(through) << "walked through the wall at line " << line;
        // And the capsule itself does not fit in the wall's middle.
        const float mx = along_x ? line * g : (across0 + across1) / 2;
        const float mz = along_x ? (across0 + across1) / 2 : line * g;
        EXPECT_FALSE(physics->capsule_fits(V(mx, 0, mz)));
      }
      // In the opening's middle the capsule stands free.
      const float cx = (o.x0 + o.x1) / 2, cz = (o.z0 + o.z1) / 2;
      EXPECT_TRUE(physics->capsule_fits(
          V(along_x ? std::round(cx / g) * g : cx, 0, along_x ? cz : std::round(cz / g) * g)));
      // A real opening in the mesh: a horizontal ray along the wall's line at
      // 1 m height hits nothing inside the opening, and the lintel above it.
      const float y = 1.0f;
      const V mid(cx, y, cz);
      const V dir = along_x ? V(0, 0, 1) : V(1, 0, 0);
      EXPECT_FALSE(physics->ray_cast(mid - dir * 0.12f, mid + dir * 0.12f));
      EXPECT_TRUE(physics->ray_cast(V(cx, 2.3f, cz) - dir * 0.12f, V(cx, 2.3f, cz) + dir * 0.12f));
    }
  }
}

// Which room a grid position lies in, or -1 (a doorway).
int room_at(const GeneratedApartment& a, float x, float z) {
  for (std::size_t k = 0; k < a.rooms.size(); ++k)
    if (a.rooms[k].interior.contains(x, z)) return static_cast<int>(k);
  return -1;
}

TEST_F(Apartments, EveryRoomReachableFromEveryOther) {
  for (const auto& a : apartments_) {
    SCOPED_TRACE(a.scene.name);
    auto world = make_world(a.scene, WorldOptions{});
    ASSERT_TRUE(world) << world.error().message;
    const NavGraph& graph = (*world)->graph;
    const float g = graph.config().grid_size;
    EXPECT_EQ(graph.position_count(), a.positions);
    // Positions per room; the graph is one connected region, so a walk from
    // any room's position reaches a position in every other room.
    std::vector<int> per_room(a.rooms.size(), 0);
    std::vector<int> any_in(a.rooms.size(), -1);
    for (int p = 0; p < graph.position_count(); ++p) {
      const int r = room_at(a, graph.position(p).ix * g, graph.position(p).iz * g);
      if (r < 0) continue;
      ++per_room[static_cast<std::size_t>(r)];
      any_in[static_cast<std::size_t>(r)] = p;
    }
    for (std::size_t k = 0; k < a.rooms.size(); ++k) {
      ASSERT_GT(per_room[k], 0) << apartment_room_kind_name(a.rooms[k].kind) << " " << k;
    }
    // Independent flood fill over MoveAhead successors from each room.
    for (std::size_t from = 0; from < a.rooms.size(); ++from) {
      std::vector<std::uint8_t> seen(static_cast<std::size_t>(graph.position_count()), 0);
      std::vector<int> stack = {any_in[from]};
      seen[static_cast<std::size_t>(any_in[from])] = 1;
      while (!stack.empty()) {
        const int p = stack.back();
        stack.pop_back();
        for (int h = 0; h < graph.rotations(); ++h) {
          const int q = graph.move_target(p, h);
          if (q >= 0 && !seen[static_cast<std::size_t>(q)]) {
            seen[static_cast<std::size_t>(q)] = 1;
            stack.push_back(q);
          }
        }
      }
      for (std::size_t to = 0; to < a.rooms.size(); ++to)
        EXPECT_TRUE(seen[static_cast<std::size_t>(any_in[to])]) << from << " -> " << to;
    }
  }
}

// L* of an episode that starts in the hallway and looks for a target that is
// only in another room, against a BFS written here over (cell, heading,
// horizon) with the grid's own MoveAhead test.
TEST_F(Apartments, CrossRoomLStarMatchesIndependentBfs) {
  const GeneratedApartment& a = apartments_.front();
  auto world = make_world(a.scene, WorldOptions{});
  ASSERT_TRUE(world) << world.error().message;
  const World& w = **world;
  const NavGraph& graph = w.graph;
  const ProtocolConfig& pc = w.protocol;
  const float g = pc.grid_size;
  // A target category present in exactly one room (not the hallway).
  std::string category;
  int target_room = -1;
  for (const char* c : {"Fridge", "Toaster", "Television", "AlarmClock", "Microwave"}) {
    std::set<int> rooms;
    for (const auto& o : a.scene.objects) {
      if (o.category != c) continue;
      const V p = o.world_bounds.center();
      rooms.insert(room_at(a, p.x(), p.z()));
    }
    if (rooms.size() == 1 && *rooms.begin() > 0) {
      category = c;
      target_room = *rooms.begin();
      break;
    }
  }
  ASSERT_FALSE(category.empty());
  const auto goal = w.visibility.states_seeing(w.physics, graph, category);
  // Start: the hallway state farthest from seeing the target.
  const std::vector<int> to_goal = distances_to_goal(graph, goal);
  int s0 = -1;
  for (int s = 0; s < graph.state_count(); ++s) {
    const AgentPose p = graph.pose(s);
    if (room_at(a, p.ix * g, p.iz * g) != 0) continue;
    if (s0 < 0 || to_goal[static_cast<std::size_t>(s)] > to_goal[static_cast<std::size_t>(s0)])
      s0 = s;
  }
  ASSERT_GE(s0, 0);
  const AgentPose start = graph.pose(s0);
  ASSERT_FALSE(goal[static_cast<std::size_t>(s0)]);
  const PathResult path = shortest_path(graph, s0, goal);
  ASSERT_TRUE(path.found);

  // Independent BFS: states as (ix, iz, rotation, horizon) keys, successors
  // by try_move_ahead on the physics world and by the protocol's rotation and
  // look rules; goal test through the graph's state index of the pose.
  auto key = [](const AgentPose& p) {
    return std::to_string(p.ix) + "," + std::to_string(p.iz) + "," + std::to_string(p.rotation) +
           "," + std::to_string(p.horizon);
  };
  std::map<std::string, int> dist;
  std::deque<AgentPose> queue = {start};
  dist[key(start)] = 0;
  int found = -1;
  while (!queue.empty() && found < 0) {
    const AgentPose p = queue.front();
    queue.pop_front();
    const int d = dist[key(p)];
    const int s = graph.state_of(p);
    ASSERT_GE(s, 0) << key(p);
    if (goal[static_cast<std::size_t>(s)]) {
      found = d + 1;  // + Done
      break;
    }
    std::vector<AgentPose> next;
    if (auto m = try_move_ahead(w.physics, pc, p)) next.push_back(*m);
    AgentPose l = p, r = p;
    l.rotation = (p.rotation + pc.rotate_step_deg) % 360;
    r.rotation = (p.rotation + 360 - pc.rotate_step_deg) % 360;
    next.push_back(l);
    next.push_back(r);
    if (p.horizon - pc.look_step_deg >= pc.horizon_min_deg) {
      AgentPose u = p;
      u.horizon -= pc.look_step_deg;
      next.push_back(u);
    }
    if (p.horizon + pc.look_step_deg <= pc.horizon_max_deg) {
      AgentPose dn = p;
      dn.horizon += pc.look_step_deg;
      next.push_back(dn);
    }
    for (const auto& q : next) {
      if (dist.emplace(key(q), d + 1).second) queue.push_back(q);
    }
  }
  EXPECT_EQ(path.optimal_actions, found) << category << " in room " << target_room;
  // A cross-room path: it leaves the hallway and ends in the target's room
  // or in a doorway looking into it.
  const AgentPose end = graph.pose(path.goal_state);
  EXPECT_NE(room_at(a, end.ix * g, end.iz * g), 0);
  EXPECT_GE(path.optimal_actions, 4);
}

TEST(ApartmentGenerator, SameSeedSameBytesOtherSeedOtherApartment) {
  auto pack = make_builtin_pack();
  const fs::path d1 = temp_dir("same1"), d2 = temp_dir("same2"), d3 = temp_dir("other");
  auto make = [&](std::uint64_t seed, const fs::path& dir) {
    ApartmentConfig c;
    c.floorplan = 5;
    c.seed = seed;
    auto a = generate_apartment(*pack, c);
    EXPECT_TRUE(a) << a.error().message;
    if (!a) return fs::path();
    auto written = write_apartment(*a, dir.string());
    EXPECT_TRUE(written) << written.error().message;
    return fs::path(written ? *written : "");
  };
  const fs::path a = make(11, d1), b = make(11, d2), c = make(12, d3);
  ASSERT_FALSE(a.empty());
  std::size_t files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(a)) {
    if (!entry.is_regular_file()) continue;
    ++files;
    const fs::path relative = fs::relative(entry.path(), a);
    ASSERT_TRUE(fs::is_regular_file(b / relative)) << relative;
    EXPECT_EQ(read_file(entry.path()), read_file(b / relative)) << relative;
  }
  EXPECT_GT(files, 5u);
  EXPECT_NE(read_file(a / "scene.json"), read_file(c / "scene.json"));
  // The written folder loads, says it is an apartment, and keeps its objects.
  auto loaded = load_scene(a.string());
  ASSERT_TRUE(loaded) << loaded.error().message;
  const auto j = nlohmann::json::parse(read_file(a / "scene.json"));
  EXPECT_EQ(j["metadata"]["room_type"], "apartment");
  EXPECT_EQ(j["room_type"], "apartment") << "scene.json names its room type";
  EXPECT_EQ(loaded->room_type, "apartment");
  EXPECT_EQ(j["metadata"]["split"], "train");
  EXPECT_GE(j["metadata"]["rooms"].size(), 5u);
  EXPECT_EQ(j["metadata"]["target_set"], "robothor");
  EXPECT_EQ(j["metadata"]["targets"].size(), 13u);
  for (const auto& r : j["metadata"]["rooms"]) EXPECT_NE(r["floor_texture"], "") << r.dump();
  // Textures written once per use into the GLBs: the folder holds the shell's.
  EXPECT_FALSE(loaded->textures.empty());
  for (const auto& d : {d1, d2, d3}) fs::remove_all(d);
}

}  // namespace
}  // namespace datnav::scenes
