#include "datnav/scenes/room_generator.h"
#include "datnav/base/random.h"
#include "room_furnishing.h"
#include "room_layout.h"

#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "datnav/assets/scene_loader.h"
#include "datnav/nav/physics.h"
#include "datnav/nav/world.h"
#include "datnav/scenes/primitive_room.h"
#include "datnav/scenes/shell_textures.h"

namespace datnav::scenes {

namespace detail {

MeshPart walls_with_openings(float width, float depth, float height, float thickness,
                             const std::vector<WallOpening>& openings, int material) {
  using V3 = Eigen::Vector3f;
  const float w = width, d = depth, h = height, t = thickness;
  MeshPart walls;
  walls.material = material;
  for (int wall = 0; wall < 4; ++wall) {
    // Along-wall span: x for walls 0 and 2 (corners included), z for 1 and 3.
    const bool along_x = wall % 2 == 0;
    const float lo = along_x ? -t : 0, hi = along_x ? w + t : d;
    std::vector<WallOpening> gaps;
    for (const auto& o : openings) {
      if (o.wall == wall) gaps.push_back(o);
    }
    std::sort(gaps.begin(), gaps.end(),
              [](const WallOpening& a, const WallOpening& b) { return a.s0 < b.s0; });
    auto piece = [&](float s0, float s1, float y0, float y1) {
      if (s1 - s0 < 1e-4f || y1 - y0 < 1e-4f) return;
      const float s = (s0 + s1) / 2, len = s1 - s0, y = (y0 + y1) / 2, hy = y1 - y0;
      V3 size, centre;
      switch (wall) {
        case 0:
          size = V3(len, hy, t), centre = V3(s, y, -t / 2);
          break;
        case 1:
          size = V3(t, hy, len), centre = V3(w + t / 2, y, s);
          break;
        case 2:
          size = V3(len, hy, t), centre = V3(s, y, d + t / 2);
          break;
        default:
          size = V3(t, hy, len), centre = V3(-t / 2, y, s);
          break;
      }
      MeshPart box = std::move(make_box_model(size, centre, material).parts[0]);
      const auto base = static_cast<std::uint32_t>(walls.positions.size());
      walls.positions.insert(walls.positions.end(), box.positions.begin(), box.positions.end());
      walls.normals.insert(walls.normals.end(), box.normals.begin(), box.normals.end());
      for (const auto index : box.indices) walls.indices.push_back(base + index);
    };
    float s = lo;
    for (const auto& g : gaps) {
      piece(s, g.s0, 0, h);
      piece(g.s0, g.s1, 0, g.y0);  // below a window's sill
      piece(g.s0, g.s1, g.y1, h);  // the lintel
      s = g.s1;
    }
    piece(s, hi, 0, h);
  }
  return walls;
}

}  // namespace detail

namespace room_layout {

void Layout::settle(GeneratedRoom& room) {
  scene_.compute_bounds();
  auto world = PhysicsWorld::build(scene_, AgentBody{});
  if (!world) throw world.error();
  const float step = 1.0f / 240.0f;
  int steps = 0;
  // At rest: slow for three chunks in a row (a rolling cup passes through
  // low speeds), after at least half a second.
  int quiet = 0;
  for (int chunk = 0; chunk < 24; ++chunk) {
    world->simulate(0.125f, step);
    steps += 30;
    quiet = world->max_dynamic_speed() < 0.005f ? quiet + 1 : 0;
    if (chunk >= 3 && quiet >= 3) break;
  }
  room.settle_steps = steps;
  float worst = 0;
  for (std::size_t i = 0; i < scene_.objects.size(); ++i) {
    SceneObject& o = scene_.objects[i];
    if (o.is_static) continue;
    const Eigen::Affine3f t = world->object_transform(static_cast<int>(i));
    const float moved = (t.translation() - o.transform.translation()).norm();
    worst = std::max(worst, moved);
    if (moved > 0.05f) throw Failure{o.id + " slid or fell off its receptacle while settling"};
    o.transform = t;
  }
  room.max_settle_displacement = worst;
  scene_.compute_bounds();
  // The settled poses must be a rest state as written: a fresh world built
  // from them (what a loader gets) keeps every object within 1 cm for 1 s.
  auto again = PhysicsWorld::build(scene_, AgentBody{});
  if (!again) throw again.error();
  again->simulate(1.0f, step);
  for (std::size_t i = 0; i < scene_.objects.size(); ++i) {
    const SceneObject& o = scene_.objects[i];
    if (o.is_static) continue;
    const float moved =
        (again->object_transform(static_cast<int>(i)).translation() - o.transform.translation())
            .norm();
    if (moved > 0.01f) throw Failure{o.id + " does not stay at rest after settling"};
  }
}

void Layout::check(GeneratedRoom& room) {
  WorldOptions options;
  auto world = make_world(scene_, options);
  if (!world) throw world.error();
  const World& w = **world;
  room.positions = w.graph.position_count();
  // Every capsule-sized spot of free floor must be reachable from the door.
  const int nx = static_cast<int>(std::lround(width_ / kGrid));
  const int nz = static_cast<int>(std::lround(depth_ / kGrid));
  for (int ix = 1; ix < nx; ++ix) {
    for (int iz = 1; iz < nz; ++iz) {
      if (w.graph.position_index(ix, iz) >= 0) continue;
      // Only floor at y = 0 (or a rug on it) counts: a bath's bottom is not floor.
      const auto floor =
          w.physics.ray_cast(V(ix * kGrid, 1.7f, iz * kGrid), V(ix * kGrid, -0.05f, iz * kGrid));
      if (!floor || floor->point.y() > 0.03f) continue;
      if (w.physics.capsule_fits(V(ix * kGrid, 0, iz * kGrid))) {
        char where[64];
        std::snprintf(where, sizeof where, "(%.2f, %.2f)", ix * kGrid, iz * kGrid);
        throw Failure{std::string("free floor at ") + where + " is cut off from the door"};
      }
    }
  }
  if (door_.wall >= 0) {
    // And every such spot in the door's corridor stub, through the doorway.
    const auto cell = [](float m) { return static_cast<int>(std::lround(m / kGrid)); };
    for (int ix = cell(stub_.x0); ix <= cell(stub_.x1); ++ix) {
      for (int iz = cell(stub_.z0); iz <= cell(stub_.z1); ++iz) {
        const float x = ix * kGrid, z = iz * kGrid;
        if (!(stub_.distance(x, z) <= 0) || w.graph.position_index(ix, iz) >= 0) continue;
        const auto floor = w.physics.ray_cast(V(x, 1.7f, z), V(x, -0.05f, z));
        if (!floor || floor->point.y() > 0.03f) continue;
        if (w.physics.capsule_fits(V(x, 0, z))) {
          char where[64];
          std::snprintf(where, sizeof where, "(%.2f, %.2f)", x, z);
          throw Failure{std::string("free floor at ") + where +
                        " in the door's corridor is cut off"};
        }
      }
    }
    const V through = wall_frame(door_wall_, door_s_, -2 * kGrid, 0);
    if (w.graph.position_index(cell(through.x()), cell(through.z())) < 0)
      throw Failure{"the door's corridor cannot be entered"};
  }
  if (plan_ && plan_->hallway) return;  // a hallway has no targets of its own
  std::vector<std::string_view> targets(targets_of(config_.type).begin(),
                                        targets_of(config_.type).end());
  for (const auto& r : required_) {
    if (std::find(targets.begin(), targets.end(), r) == targets.end()) targets.push_back(r);
  }
  for (const auto target : targets) {
    auto v = detail::target_visibility(w, scene_, target);
    if (!v) throw Failure{v.error().message};
    room.targets.push_back(*v);
  }
}

Expected<GeneratedRoom> Layout::run() {
  GeneratedRoom room;
  scene_.name = room_folder_name(config_.type, config_.floorplan);
  scene_.room_type = std::string(room_type_name(config_.type));
  try {
    if (plan_) {
      apartment_shell();
    } else {
      shell();
    }
    if (plan_ && plan_->hallway) {
      hallway();
    } else {
      switch (config_.type) {
        case RoomType::Kitchen:
          kitchen();
          break;
        case RoomType::LivingRoom:
          living_room();
          break;
        case RoomType::Bedroom:
          bedroom();
          break;
        case RoomType::Bathroom:
          bathroom();
          break;
      }
      if (plan_) robothor_objects();
    }
    statics_.reset();
    settle(room);
    check(room);
  } catch (const Failure& f) {
    return Error{f.reason};
  }
  scene_models_ = scene_.models.size();
  room.scene = std::move(scene_);
  room.object_source = std::move(source_);
  room.object_license = std::move(license_);
  room.pack = pack_.name();
  room.split = floorplan_split(config_.floorplan);
  room.floorplan = config_.floorplan;
  room.seed = config_.seed;
  room.width = width_;
  room.depth = depth_;
  room.height = height_;
  room.floor_style = floor_style_;
  room.wall_style = wall_style_;
  room.door = door_;
  room.window = window_;
  return room;
}

}  // namespace room_layout

namespace {

using namespace room_layout;

namespace fs = std::filesystem;

// Dynamic objects of a written-and-reloaded room stay within 1 cm for 1 s of
// simulation: the settled poses are a rest state as a loader will see them.
std::string scene_rest_problem(const Scene& scene) {
  static std::atomic<unsigned> counter{0};
  const fs::path dir = fs::temp_directory_path() / ("datnav-verify-" + std::to_string(getpid()) +
                                                    "-" + std::to_string(counter++));
  std::error_code ec;
  std::string problem;
  if (auto written = write_scene_folder(scene, dir.string()); !written) {
    problem = written.error().message;
  } else if (auto loaded = load_scene(dir.string()); !loaded) {
    problem = loaded.error().message;
  } else if (auto world = PhysicsWorld::build(*loaded, AgentBody{}); !world) {
    problem = world.error().message;
  } else {
    world->simulate(1.0f);
    for (std::size_t i = 0; i < loaded->objects.size() && problem.empty(); ++i) {
      const SceneObject& o = loaded->objects[i];
      if (o.is_static) continue;
      const float moved =
          (world->object_transform(static_cast<int>(i)).translation() - o.transform.translation())
              .norm();
      if (moved > 0.01f) problem = o.id + " does not stay at rest once written and loaded back";
    }
  }
  fs::remove_all(dir, ec);
  return problem;
}

}  // namespace

namespace detail {

std::string rest_problem(const Scene& scene) { return scene_rest_problem(scene); }

Expected<TargetVisibility> target_visibility(const World& world, const Scene& scene,
                                             std::string_view target) {
  TargetVisibility v;
  v.category = std::string(target);
  for (const auto& o : scene.objects) v.instances += o.category == target;
  if (v.instances == 0) return Error{"no " + v.category};
  const auto goal = world.visibility.states_seeing(world.physics, world.graph, v.category);
  v.states_seeing = static_cast<int>(std::count(goal.begin(), goal.end(), 1));
  if (v.states_seeing == 0) return Error{v.category + " is not visible from any reachable state"};
  return v;
}

Expected<FurnishedRoom> furnish_room(AssetPack& pack, const GenerateConfig& config,
                                     const RoomPlan& plan, std::uint64_t key) {
  std::string last;
  for (int attempt = 0; attempt < config.max_attempts; ++attempt) {
    Layout layout(pack, config, plan, mix(key ^ mix(0xA77E0000ull + std::uint64_t(attempt))));
    Expected<GeneratedRoom> room = Error{};
    try {
      room = layout.run();
    } catch (const Error& e) {
      return Error{e.message};  // an asset could not be read: not worth retrying
    }
    if (room) {
      room->attempt = attempt;
      FurnishedRoom out{std::move(room).value(), layout.model_assets()};
      for (int m = 0; m < 3; ++m) out.shell_metres[m] = layout.shell_metres(m);
      return out;
    }
    last = room.error().message;
  }
  return Error{"no layout passed the checks in " + std::to_string(config.max_attempts) +
               " attempts (last: " + last + ")"};
}

}  // namespace detail

std::string_view floorplan_split(int floorplan) {
  if (floorplan <= 20) return "train";
  return floorplan % 2 == 1 ? "val" : "test";
}

std::string room_folder_name(RoomType type, int floorplan) {
  char number[8];
  std::snprintf(number, sizeof number, "%02d", floorplan);
  return std::string(room_type_name(type)) + "_" + number;
}

Expected<GeneratedRoom> generate_room(AssetPack& pack, const GenerateConfig& config) {
  const std::string name = room_folder_name(config.type, config.floorplan);
  if (config.floorplan < 1 || config.floorplan > kFloorplansPerType) {
    return make_error(name, "floorplan must be in 1-" + std::to_string(kFloorplansPerType));
  }
  std::string last;
  for (int attempt = 0; attempt < config.max_attempts; ++attempt) {
    Layout layout(pack, config, attempt);
    Expected<GeneratedRoom> room = Error{};
    try {
      room = layout.run();
    } catch (const Error& e) {
      return make_error(name, e.message);  // an asset could not be read: not worth retrying
    }
    if (room) {
      const std::string problem = scene_rest_problem(room->scene);
      if (problem.empty()) {
        room->attempt = attempt;
        return room;
      }
      last = problem;
      continue;
    }
    last = room.error().message;
  }
  return make_error(name, "no layout passed the checks in " + std::to_string(config.max_attempts) +
                              " attempts (last: " + last + ")");
}

namespace detail {

Expected<std::string> write_scene_atomically(const Scene& scene, const std::string& parent,
                                             const SceneFolderExtras& extras) {
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec || !fs::is_directory(parent)) {
    return make_error(parent, "cannot create the output folder" + (ec ? ": " + ec.message() : ""));
  }
  const fs::path final_dir = fs::path(parent) / scene.name;
  const fs::path temp =
      fs::path(parent) / ("." + scene.name + ".partial-" + std::to_string(getpid()));
  fs::remove_all(temp, ec);
  auto written = write_scene_folder(scene, temp.string(), extras);
  if (!written) {
    fs::remove_all(temp, ec);
    return written.error();
  }
  fs::remove_all(final_dir, ec);
  fs::rename(temp, final_dir, ec);
  if (ec) {
    fs::remove_all(temp, ec);
    return make_error(final_dir.string(),
                      "cannot move the finished room into place: " + ec.message());
  }
  return final_dir.string();
}

}  // namespace detail

Expected<std::string> write_room(const GeneratedRoom& room, const std::string& parent) {
  nlohmann::json meta = {{"generator", "datnav gen-scenes"},
                         {"seed", room.seed},
                         {"floorplan", room.floorplan},
                         {"split", room.split},
                         {"pack", room.pack},
                         {"attempt", room.attempt},
                         {"interior_size_m", {room.width, room.depth}},
                         {"ceiling_height_m", room.height},
                         {"floor_texture", room.floor_style},
                         {"wall_texture", room.wall_style},
                         {"triangles", room.scene.triangle_count()},
                         {"reachable_positions", room.positions},
                         {"settle_steps", room.settle_steps},
                         {"max_settle_displacement_m", room.max_settle_displacement}};
  nlohmann::json targets = nlohmann::json::object();
  for (const auto& t : room.targets)
    targets[t.category] = {{"instances", t.instances}, {"states_seeing", t.states_seeing}};
  meta["targets"] = targets;
  // Openings only (a library of panels keeps its old metadata, byte for byte).
  for (const auto& [key, o] :
       {std::pair<const char*, const RoomOpening&>{"door_opening", room.door},
        {"window_opening", room.window}}) {
    if (o.wall >= 0)
      meta[key] = {{"wall", o.wall}, {"along_m", {o.s0, o.s1}}, {"height_m", {o.y0, o.y1}}};
  }
  std::map<std::string, std::string> credits;
  for (std::size_t i = 0; i < room.object_source.size(); ++i)
    credits[room.object_source[i]] = room.object_license[i];
  nlohmann::json attribution = nlohmann::json::array();
  attribution.push_back(
      {{"source", "datnav room shell (floor, walls, ceiling)"}, {"license", "CC0-1.0"}});
  for (const auto& [source, license] : credits)
    attribution.push_back({{"source", source}, {"license", license}});
  SceneFolderExtras extras{room.object_source, room.object_license, meta.dump(),
                           attribution.dump()};
  return detail::write_scene_atomically(room.scene, parent, extras);
}

}  // namespace datnav::scenes
