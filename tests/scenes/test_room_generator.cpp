#include "datnav/scenes/room_generator.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "datnav/assets/scene_loader.h"
#include "datnav/nav/physics.h"
#include "datnav/nav/world.h"
#include "datnav/scenes/sh3d_catalog.h"
#include "datnav/scenes/shell_textures.h"

namespace datnav::scenes {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("datnav_gen_" + name + "_" + std::to_string(getpid()));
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

GeneratedRoom generate(AssetPack& pack, RoomType type, int floorplan, std::uint64_t seed = 0) {
  GenerateConfig c;
  c.type = type;
  c.floorplan = floorplan;
  c.seed = seed;
  auto room = generate_room(pack, c);
  EXPECT_TRUE(room) << room.error().message;
  return room ? std::move(room).value() : GeneratedRoom{};
}

constexpr RoomType kTypes[] = {RoomType::Kitchen, RoomType::LivingRoom, RoomType::Bedroom,
                               RoomType::Bathroom};

TEST(Floorplans, SplitAndNames) {
  for (int f = 1; f <= 20; ++f) EXPECT_EQ(floorplan_split(f), "train") << f;
  for (int f : {21, 23, 25, 27, 29}) EXPECT_EQ(floorplan_split(f), "val") << f;
  for (int f : {22, 24, 26, 28, 30}) EXPECT_EQ(floorplan_split(f), "test") << f;
  EXPECT_EQ(room_folder_name(RoomType::LivingRoom, 7), "living_room_07");
  EXPECT_EQ(room_folder_name(RoomType::Bathroom, 30), "bathroom_30");
}

TEST(Generator, OutOfRangeFloorplanFails) {
  auto pack = make_builtin_pack();
  for (int f : {0, 31, -2}) {
    GenerateConfig c;
    c.floorplan = f;
    auto room = generate_room(*pack, c);
    ASSERT_FALSE(room);
    EXPECT_NE(room.error().message.find("floorplan must be in 1-30"), std::string::npos);
  }
}

// Every type's targets present and visible from a reachable state, in the
// room as generated and after writing it and loading it back.
TEST(Generator, TargetsPresentAndVisibleEveryType) {
  auto pack = make_builtin_pack();
  const fs::path dir = temp_dir("targets");
  for (RoomType type : kTypes) {
    for (int floorplan : {1, 12, 22, 29}) {
      SCOPED_TRACE(room_folder_name(type, floorplan));
      const GeneratedRoom room = generate(*pack, type, floorplan);
      ASSERT_EQ(room.targets.size(), targets_of(type).size());
      for (const auto& t : room.targets) {
        EXPECT_GE(t.instances, 1) << t.category;
        EXPECT_GT(t.states_seeing, 0) << t.category;
      }
      EXPECT_EQ(room.split, floorplan_split(floorplan));
      EXPECT_LT(room.scene.triangle_count(), 15000u);
      EXPECT_GT(room.positions, 20);
      auto written = write_room(room, dir.string());
      ASSERT_TRUE(written) << written.error().message;
      auto world = open_world(*written);
      ASSERT_TRUE(world) << world.error().message;
      const SceneSummary s = summarize(**world);
      EXPECT_TRUE(s.missing_targets.empty());
      EXPECT_EQ(s.positions, room.positions);
      for (const auto& c : s.categories) {
        if (c.is_target) {
          EXPECT_GT(c.states_seeing, 0) << c.category;
        }
      }
    }
  }
  fs::remove_all(dir);
}

TEST(Generator, RoomSizesByType) {
  auto pack = make_builtin_pack();
  float bath_max = 0, living_max = 0;
  for (int f = 1; f <= 10; ++f) {
    const GeneratedRoom bath = generate(*pack, RoomType::Bathroom, f);
    const GeneratedRoom living = generate(*pack, RoomType::LivingRoom, f);
    EXPECT_GE(std::min(bath.width, bath.depth), 2.0f);
    EXPECT_LE(std::max(bath.width, bath.depth), 4.0f);
    bath_max = std::max(bath_max, bath.width * bath.depth);
    living_max = std::max(living_max, living.width * living.depth);
    EXPECT_LE(std::max(living.width, living.depth), 9.0f);
    EXPECT_GT(living.width * living.depth, bath.width * bath.depth);
  }
  EXPECT_GT(living_max, 2 * bath_max);
}

TEST(Generator, SameSeedSameBytesOtherSeedOtherRoom) {
  auto pack_a = make_builtin_pack();
  auto pack_b = make_builtin_pack();
  const fs::path a = temp_dir("det_a"), b = temp_dir("det_b"), c = temp_dir("det_c");
  for (RoomType type : {RoomType::Kitchen, RoomType::LivingRoom}) {
    ASSERT_TRUE(write_room(generate(*pack_a, type, 5, 11), a.string()));
    ASSERT_TRUE(write_room(generate(*pack_b, type, 5, 11), b.string()));
    ASSERT_TRUE(write_room(generate(*pack_b, type, 5, 12), c.string()));
  }
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(a)) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), a);
    ASSERT_TRUE(fs::exists(b / rel)) << rel;
    EXPECT_EQ(read_file(entry.path()), read_file(b / rel)) << rel;
    ++files;
  }
  EXPECT_GT(files, 10);
  EXPECT_NE(read_file(a / "kitchen_05" / "scene.json"), read_file(c / "kitchen_05" / "scene.json"));
  for (const auto& p : {a, b, c}) fs::remove_all(p);
}

// Floors and walls are textured by default, in a style of the room type,
// with uvs in world metres; textures off gives plain colours and the same
// layout (the looks have an RNG stream of their own).
TEST(Generator, TexturedShellAndTheSameLayoutWithoutTextures) {
  auto pack = make_builtin_pack();
  std::set<std::string> floors, walls;
  for (int floorplan = 1; floorplan <= 6; ++floorplan) {
    const GeneratedRoom room = generate(*pack, RoomType::Bathroom, floorplan, 3);
    floors.insert(room.floor_style);
    walls.insert(room.wall_style);
    EXPECT_TRUE(room.floor_style == "tiles" || room.floor_style == "planks") << room.floor_style;
    int textured_shell = 0;
    for (const auto& piece : room.scene.architecture) {
      for (const auto& part : room.scene.models[piece.model].parts) {
        const Material& m = room.scene.materials[part.material];
        if (m.texture < 0) continue;
        ++textured_shell;
        EXPECT_EQ(part.uvs.size(), part.positions.size());
        EXPECT_EQ(room.scene.textures[m.texture].width, kShellTextureSide);
      }
    }
    EXPECT_EQ(textured_shell, 6)
        << "floor, walls, and the door stub's floor, side walls and end wall (ceilings plain)";
    GenerateConfig c;
    c.type = RoomType::Bathroom;
    c.floorplan = floorplan;
    c.seed = 3;
    c.textures = false;
    auto plain = generate_room(*pack, c);
    ASSERT_TRUE(plain) << plain.error().message;
    EXPECT_TRUE(plain->scene.textures.empty());
    EXPECT_EQ(plain->floor_style, "");
    ASSERT_EQ(plain->scene.objects.size(), room.scene.objects.size());
    for (std::size_t i = 0; i < room.scene.objects.size(); ++i) {
      EXPECT_EQ(plain->scene.objects[i].id, room.scene.objects[i].id);
      EXPECT_TRUE(plain->scene.objects[i].transform.isApprox(room.scene.objects[i].transform));
    }
  }
  EXPECT_GE(floors.size() + walls.size(), 3u) << "styles vary over floorplans";
}

// World point `offset` m into the room from wall `wall`'s inner face
// (negative: outside), at `s` along it and `y` up (RoomOpening's frame).
Eigen::Vector3f wall_point(const GeneratedRoom& room, int wall, float s, float offset, float y) {
  switch (wall) {
    case 0:
      return {s, y, offset};
    case 1:
      return {room.width - offset, y, s};
    case 2:
      return {s, y, room.depth - offset};
    default:
      return {offset, y, s};
  }
}

int grid_index(const World& w, const Eigen::Vector3f& p) {
  const float g = w.protocol.grid_size;
  return w.graph.position_index(static_cast<int>(std::lround(p.x() / g)),
                                static_cast<int>(std::lround(p.z() / g)));
}

// The door is a real opening the capsule walks through into a corridor stub
// (reachable floor, closed by the door panel) while the wall beside it stops
// the capsule; as written and loaded back.
TEST(Generator, DoorOpensOntoAWalkableCorridorStub) {
  auto pack = make_builtin_pack();
  const fs::path dir = temp_dir("door");
  for (RoomType type : kTypes) {
    for (int floorplan : {1, 2, 22}) {
      const GeneratedRoom room = generate(*pack, type, floorplan);
      SCOPED_TRACE(room.scene.name);
      const RoomOpening& door = room.door;
      ASSERT_GE(door.wall, 0);
      EXPECT_NEAR(door.s1 - door.s0, kRoomDoorWidth, 1e-4f);
      EXPECT_FLOAT_EQ(door.y0, 0);
      EXPECT_FLOAT_EQ(door.y1, kRoomDoorHeight);
      auto written = write_room(room, dir.string());
      ASSERT_TRUE(written) << written.error().message;
      auto opened = open_world(*written);
      ASSERT_TRUE(opened) << opened.error().message;
      const World& w = **opened;
      const float s = (door.s0 + door.s1) / 2, t = kRoomWallThickness;
      const float g = w.protocol.grid_size;
      EXPECT_NEAR(std::remainder(s, g), 0, 1e-4f) << "centred on a grid line";
      // Through the doorway: reachable cells on the door's line from inside
      // the room to 1 m into the stub, and the capsule sweeps through freely.
      for (float offset : {0.5f, 0.25f, 0.0f, -0.25f, -0.5f, -0.75f, -1.0f}) {
        EXPECT_GE(grid_index(w, wall_point(room, door.wall, s, offset, 0)), 0) << offset;
      }
      EXPECT_TRUE(w.physics.capsule_sweep_free(wall_point(room, door.wall, s, 0.5f, 0),
                                               wall_point(room, door.wall, s, -1.0f, 0)));
      // Beside the door the wall stops the capsule, and there is no way round.
      const float beside = door.s1 + 0.5f;
      if (beside < (door.wall % 2 == 0 ? room.width : room.depth) - 0.3f) {
        EXPECT_FALSE(w.physics.capsule_sweep_free(wall_point(room, door.wall, beside, 0.5f, 0),
                                                  wall_point(room, door.wall, beside, -0.6f, 0)));
        EXPECT_FALSE(w.physics.capsule_fits(wall_point(room, door.wall, beside, -t / 2, 0)));
      }
      // The stub's end is closed by the door panel, the "Door" object.
      int doors = 0;
      for (const auto& o : w.scene->objects) {
        if (o.category != "Door") continue;
        ++doors;
        const Eigen::Vector3f c = o.world_bounds.center();
        const Eigen::Vector3f end = wall_point(room, door.wall, s, -(t + kRoomDoorStubDepth), 0);
        EXPECT_LT(Eigen::Vector2f(c.x() - end.x(), c.z() - end.z()).norm(), 0.1f);
        EXPECT_TRUE(o.is_static);
      }
      EXPECT_EQ(doors, 1);
      EXPECT_LT(grid_index(w, wall_point(room, door.wall, s, -(t + kRoomDoorStubDepth), 0)), 0)
          << "nothing beyond the panel";
      // A ray along the corridor ends on the panel, 1.35 m beyond the inner face.
      const auto hit = w.physics.ray_cast(wall_point(room, door.wall, s, 0.5f, 1.2f),
                                          wall_point(room, door.wall, s, -3.0f, 1.2f));
      ASSERT_TRUE(hit);
      ASSERT_GE(hit->object, 0);
      EXPECT_EQ(w.scene->objects[hit->object].category, "Door");
    }
  }
  fs::remove_all(dir);
}

// The window is an opening onto the backdrop: a ray through it ends on the
// glass (textured rooms) or on the backdrop 2 m out (plain ones), a ray
// beside it on the wall; the capsule cannot pass, and there is no floor
// outside.
TEST(Generator, WindowIsAnOpeningOntoABackdropAndNotPassable) {
  auto pack = make_builtin_pack();
  int windows = 0;
  for (bool textures : {true, false}) {
    for (RoomType type : kTypes) {
      for (int floorplan : {1, 3, 26}) {
        GenerateConfig c;
        c.type = type;
        c.floorplan = floorplan;
        c.textures = textures;
        auto generated = generate_room(*pack, c);
        ASSERT_TRUE(generated) << generated.error().message;
        const GeneratedRoom& room = *generated;
        SCOPED_TRACE(room.scene.name + (textures ? " textured" : " plain"));
        const RoomOpening& win = room.window;
        if (win.wall < 0) continue;
        ++windows;
        EXPECT_GT(win.y0, 0.9f) << "a sill";
        auto made = make_world(room.scene);
        ASSERT_TRUE(made) << made.error().message;
        const World& w = **made;
        const float t = kRoomWallThickness;
        const float s = (win.s0 + win.s1) / 2;
        // Between the mullion and a jamb, at 0.3 of the window's height.
        const float along = s + (win.s1 - win.s0) / 4, y = win.y0 + 0.3f * (win.y1 - win.y0);
        const auto hit = w.physics.ray_cast(wall_point(room, win.wall, along, 1.0f, y),
                                            wall_point(room, win.wall, along, -5.0f, y));
        ASSERT_TRUE(hit);
        const float reached = 1.0f - 6.0f * hit->fraction;  // offset from the inner face, m
        if (textures) {
          ASSERT_GE(hit->object, 0);
          EXPECT_EQ(w.scene->objects[hit->object].category, "Window");
          EXPECT_LT(reached, -0.03f) << "the glass, inside the wall's thickness";
        } else {
          EXPECT_EQ(hit->object, -1);
          EXPECT_NEAR(reached, -(t + 2.0f), 0.01f) << "the backdrop";
        }
        // Beside the window (things on or against the wall aside), the wall.
        const float length = win.wall % 2 == 0 ? room.width : room.depth;
        const float side = win.s1 + 0.3f < length - 0.05f ? win.s1 + 0.3f : win.s0 - 0.3f;
        bool wall = false;
        for (const auto& h : w.physics.ray_cast_all(wall_point(room, win.wall, side, 1.0f, y),
                                                    wall_point(room, win.wall, side, -5.0f, y))) {
          if (h.object >= 0) continue;
          EXPECT_NEAR(1.0f - 6.0f * h.fraction, 0, 0.01f) << "the wall's inner face";
          wall = true;
          break;
        }
        EXPECT_TRUE(wall);
        // Not passable, and nothing to stand on outside.
        EXPECT_FALSE(w.physics.capsule_sweep_free(wall_point(room, win.wall, s, 0.5f, 0),
                                                  wall_point(room, win.wall, s, -1.0f, 0)));
        for (float out : {-0.25f, -1.0f, -2.0f}) {
          EXPECT_LT(grid_index(w, wall_point(room, win.wall, s, out, 0)), 0) << out;
          const Eigen::Vector3f p = wall_point(room, win.wall, s, out, 0);
          EXPECT_FALSE(
              w.physics.ray_cast(p + Eigen::Vector3f(0, 1.0f, 0), p - Eigen::Vector3f(0, 3.0f, 0)))
              << "no floor outside at " << out;
        }
      }
    }
  }
  EXPECT_GE(windows, 16);
}

// The panel style keeps the library before openings: closed walls (four
// pieces), the door and window panels mounted inside the room, no openings.
TEST(Generator, PanelStyleKeepsClosedWalls) {
  auto pack = make_builtin_pack();
  for (RoomType type : kTypes) {
    GenerateConfig c;
    c.type = type;
    c.floorplan = 5;
    c.doors = DoorStyle::Panel;
    c.windows = WindowStyle::Panel;
    auto room = generate_room(*pack, c);
    ASSERT_TRUE(room) << room.error().message;
    SCOPED_TRACE(room->scene.name);
    EXPECT_EQ(room->door.wall, -1);
    EXPECT_EQ(room->window.wall, -1);
    EXPECT_EQ(room->scene.architecture.size(), 6u) << "floor, ceiling, four walls";
    for (const auto& o : room->scene.objects) {
      if (o.category != "Door" && o.category != "Window") continue;
      const Eigen::Vector3f c = o.world_bounds.center();
      EXPECT_TRUE(c.x() > 0 && c.x() < room->width && c.z() > 0 && c.z() < room->depth) << o.id;
    }
    // The default has the openings, on the same walls as drawn for the panels.
    c.doors = DoorStyle::Opening;
    c.windows = WindowStyle::Opening;
    auto open = generate_room(*pack, c);
    ASSERT_TRUE(open) << open.error().message;
    EXPECT_GE(open->door.wall, 0);
    EXPECT_GT(open->positions, 0);
  }
}

// Dropped objects rest on their receptacle: no penetration, no motion when
// simulated again, and the surface right below each one is its parent.
TEST(Generator, SettledObjectsRestOnTheirReceptacles) {
  auto pack = make_builtin_pack();
  for (RoomType type : {RoomType::Kitchen, RoomType::LivingRoom, RoomType::Bedroom}) {
    for (int floorplan : {2, 24}) {
      const GeneratedRoom room = generate(*pack, type, floorplan);
      SCOPED_TRACE(room.scene.name);
      EXPECT_LT(room.max_settle_displacement, 0.05f);
      auto world = PhysicsWorld::build(room.scene, AgentBody{});
      ASSERT_TRUE(world) << world.error().message;
      EXPECT_EQ(world->count_penetrations(0.005f), 0);
      int dynamic = 0;
      for (std::size_t i = 0; i < room.scene.objects.size(); ++i) {
        const SceneObject& o = room.scene.objects[i];
        if (o.is_static) continue;
        ++dynamic;
        ASSERT_GE(o.parent, 0) << o.id;
        const Eigen::Vector3f c = o.world_bounds.center();
        const float bottom = o.world_bounds.min().y();
        bool found = false;
        for (const auto& hit : world->ray_cast_all(Eigen::Vector3f(c.x(), bottom + 0.02f, c.z()),
                                                   Eigen::Vector3f(c.x(), bottom - 0.5f, c.z()))) {
          if (hit.object == static_cast<int>(i)) continue;
          EXPECT_EQ(hit.object, o.parent) << o.id;
          EXPECT_NEAR(hit.point.y(), bottom, 0.015f) << o.id;
          found = true;
          break;
        }
        EXPECT_TRUE(found) << o.id << " has nothing below it";
      }
      EXPECT_GE(dynamic, 3);
      world->simulate(0.5f);
      EXPECT_LT(world->max_dynamic_speed(), 0.02f);
      for (std::size_t i = 0; i < room.scene.objects.size(); ++i) {
        if (room.scene.objects[i].is_static) continue;
        const float moved = (world->object_transform(static_cast<int>(i)).translation() -
                             room.scene.objects[i].transform.translation())
                                .norm();
        EXPECT_LT(moved, 0.01f) << room.scene.objects[i].id;
      }
    }
  }
}

TEST(Generator, RoundTripKeepsIdsCategoriesTransformsBounds) {
  auto pack = make_builtin_pack();
  const fs::path dir = temp_dir("roundtrip");
  const GeneratedRoom room = generate(*pack, RoomType::Kitchen, 23);
  auto written = write_room(room, dir.string());
  ASSERT_TRUE(written) << written.error().message;
  EXPECT_EQ(fs::path(*written).filename(), "kitchen_23");
  auto loaded = load_scene(*written);
  ASSERT_TRUE(loaded) << loaded.error().message;
  ASSERT_EQ(loaded->objects.size(), room.scene.objects.size());
  EXPECT_EQ(loaded->room_type, room.scene.room_type);
  EXPECT_EQ(loaded->architecture.size(), room.scene.architecture.size());
  for (std::size_t i = 0; i < room.scene.objects.size(); ++i) {
    const SceneObject &a = room.scene.objects[i], &b = loaded->objects[i];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.category, b.category);
    EXPECT_EQ(a.is_static, b.is_static);
    EXPECT_EQ(a.parent, b.parent);
    EXPECT_TRUE(a.transform.matrix().isApprox(b.transform.matrix(), 1e-5f)) << a.id;
    EXPECT_LT((a.world_bounds.min() - b.world_bounds.min()).norm(), 1e-3f) << a.id;
    EXPECT_LT((a.world_bounds.max() - b.world_bounds.max()).norm(), 1e-3f) << a.id;
  }
  EXPECT_EQ(loaded->triangle_count(), room.scene.triangle_count());
  // scene.json records the split, the pack and each model's source and licence.
  const auto j = nlohmann::json::parse(read_file(fs::path(*written) / "scene.json"));
  EXPECT_EQ(j["metadata"]["split"], "val");
  EXPECT_EQ(j["metadata"]["pack"], "builtin");
  EXPECT_EQ(j["metadata"]["floorplan"], 23);
  for (const auto& o : j["objects"]) {
    EXPECT_FALSE(o["source"].get<std::string>().empty());
    EXPECT_EQ(o["license"], "CC0-1.0");
  }
  EXPECT_GE(j["attribution"].size(), 5u);
  fs::remove_all(dir);
}

TEST(WriteRoom, UnwritableFolderFailsAndLeavesNothing) {
  auto pack = make_builtin_pack();
  const GeneratedRoom room = generate(*pack, RoomType::Bathroom, 3);
  const fs::path dir = temp_dir("unwritable");
  { std::ofstream(dir / "a_file") << "x"; }
  auto written = write_room(room, (dir / "a_file" / "lib").string());
  ASSERT_FALSE(written);
  EXPECT_NE(written.error().message.find("a_file"), std::string::npos);
  // Rewriting over an existing room replaces it whole, and leaves no temporary folder.
  fs::create_directories(dir / "lib" / "bathroom_03");
  { std::ofstream(dir / "lib" / "bathroom_03" / "stale.txt") << "old"; }
  ASSERT_TRUE(write_room(room, (dir / "lib").string()));
  EXPECT_FALSE(fs::exists(dir / "lib" / "bathroom_03" / "stale.txt"));
  EXPECT_TRUE(fs::exists(dir / "lib" / "bathroom_03" / "scene.json"));
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir / "lib")) entries += e.is_directory();
  EXPECT_EQ(entries, 1);
  fs::remove_all(dir);
}

TEST(Generator, Sh3dPackRoomsAreValid) {
  if (sh3d_archives().empty()) GTEST_SKIP() << "sweethome3d-furniture is not installed";
  auto pack = make_sh3d_pack(kSh3dFurnitureDir);
  ASSERT_TRUE(pack) << pack.error().message;
  const fs::path dir = temp_dir("sh3d");
  for (RoomType type : kTypes) {
    const GeneratedRoom room = generate(**pack, type, 4);
    SCOPED_TRACE(room.scene.name);
    EXPECT_EQ(room.pack, "sh3d");
    EXPECT_LT(room.scene.triangle_count(), 15000u);
    for (const auto& t : room.targets) EXPECT_GT(t.states_seeing, 0) << t.category;
    int real = 0;
    for (const auto& s : room.object_source) real += s.find("sweethome3d-furniture") == 0;
    EXPECT_GT(real * 2, static_cast<int>(room.object_source.size())) << "mostly real models";
    auto world = PhysicsWorld::build(room.scene, AgentBody{});
    ASSERT_TRUE(world);
    EXPECT_EQ(world->count_penetrations(0.005f), 0);
    auto written = write_room(room, dir.string());
    ASSERT_TRUE(written) << written.error().message;
    auto reopened = open_world(*written);
    ASSERT_TRUE(reopened) << reopened.error().message;
    EXPECT_TRUE(summarize(**reopened).missing_targets.empty());
    // As loaded back, the dropped objects are at rest.
    World& w = **reopened;
    w.physics.simulate(1.0f);
    for (std::size_t i = 0; i < w.scene->objects.size(); ++i) {
      const SceneObject& o = w.scene->objects[i];
      if (o.is_static) continue;
      const float moved = (w.physics.object_transform(static_cast<int>(i)).translation() -
                           o.transform.translation())
                              .norm();
      EXPECT_LT(moved, 0.01f) << o.id;
    }
    // Textured: the models' textures and the shell's come back from the GLBs.
    EXPECT_GE(w.scene->textures.size(), 2u);
  }
  // Same seed, same bytes, textures included, from a second pack.
  auto other = make_sh3d_pack(kSh3dFurnitureDir);
  ASSERT_TRUE(other) << other.error().message;
  const fs::path again = temp_dir("sh3d_again");
  for (RoomType type : kTypes) ASSERT_TRUE(write_room(generate(**other, type, 4), again.string()));
  int glbs = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), dir);
    EXPECT_EQ(read_file(entry.path()), read_file(again / rel)) << rel;
    glbs += rel.extension() == ".glb";
  }
  EXPECT_GT(glbs, 40);
  fs::remove_all(dir);
  fs::remove_all(again);
}

}  // namespace
}  // namespace datnav::scenes
