#include "datnav/scenes/apartment_generator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "datnav/base/random.h"
#include "datnav/nav/world.h"
#include "datnav/scenes/shell_textures.h"
#include "room_furnishing.h"

namespace datnav::scenes {
namespace {

using V = Eigen::Vector3f;
using detail::RoomPlan;
using detail::WallOpening;

constexpr float kCell = 0.25f;       // plan cell = navigation grid step, m
constexpr float kHalfWall = 0.125f;  // each room's half of a one-cell wall, m
constexpr float kDoorHeight = 2.1f;  // top of a doorway, m
constexpr float kSlab = 0.1f;        // floor and ceiling thickness, m
constexpr auto mix = splitmix64;

struct Draw {
  std::uint64_t key = 0, counter = 0;
  std::uint64_t next() { return mix(key ^ mix(++counter)); }
  float uniform() { return static_cast<float>(next() >> 40) * (1.0f / 16777216.0f); }
  int below(int n) {
    return n <= 1 ? 0 : static_cast<int>((next() >> 33) % static_cast<std::uint64_t>(n));
  }
  int between(int lo, int hi) { return lo + below(hi - lo + 1); }  // inclusive
  bool chance(float p) { return uniform() < p; }
};

// Plan cells: a room's interior is cells [x0, x1) x [z0, z1), i.e. world
// [x0, x1] * kCell; walls are one cell thick.
struct CellRect {
  int x0 = 0, z0 = 0, x1 = 0, z1 = 0;
  int width() const { return x1 - x0; }
  int depth() const { return z1 - z0; }
};

// A doorway through the one-cell wall at `wall_cell` (a z row when
// along_x, else an x column), open over cells [c0, c1) along it.
struct PlanDoor {
  int room_a = 0, room_b = 0;
  bool along_x = true;
  int wall_cell = 0, c0 = 0, c1 = 0;
};

struct Plan {
  std::vector<ApartmentRoomKind> kinds;
  std::vector<CellRect> rects;
  std::vector<RoomPlan> rooms;
  std::vector<PlanDoor> doors;
  int cells_x = 0, cells_z = 0;  // outer size, walls included
  float height = 0;
};

// Width range (cells) and least depth (cells) of a room along a row.
void size_of(ApartmentRoomKind kind, int& lo_w, int& hi_w, int& lo_d) {
  switch (kind) {
    case ApartmentRoomKind::Kitchen:
      lo_w = 14, hi_w = 20, lo_d = 14;
      break;
    case ApartmentRoomKind::LivingRoom:
      lo_w = 18, hi_w = 26, lo_d = 16;
      break;
    case ApartmentRoomKind::Bedroom:
      lo_w = 14, hi_w = 20, lo_d = 14;
      break;
    default:
      lo_w = 9, hi_w = 13, lo_d = 10;
      break;
  }
}

RoomType room_type_of(ApartmentRoomKind kind) {
  switch (kind) {
    case ApartmentRoomKind::Kitchen:
      return RoomType::Kitchen;
    case ApartmentRoomKind::LivingRoom:
      return RoomType::LivingRoom;
    case ApartmentRoomKind::Bedroom:
      return RoomType::Bedroom;
    default:
      return RoomType::Bathroom;
  }
}

// Local wall of `rect` that the door runs through, and its span along it, m.
WallOpening opening_in(const CellRect& rect, const PlanDoor& d) {
  WallOpening o;
  o.y0 = 0;
  o.y1 = kDoorHeight;
  if (d.along_x) {
    o.wall = d.wall_cell < rect.z0 ? 0 : 2;
    o.s0 = static_cast<float>(d.c0 - rect.x0) * kCell;
    o.s1 = static_cast<float>(d.c1 - rect.x0) * kCell;
  } else {
    o.wall = d.wall_cell < rect.x0 ? 3 : 1;
    o.s0 = static_cast<float>(d.c0 - rect.z0) * kCell;
    o.s1 = static_cast<float>(d.c1 - rect.z0) * kCell;
  }
  return o;
}

Plan make_plan(Draw& draw) {
  Plan plan;
  std::vector<ApartmentRoomKind> rows = {ApartmentRoomKind::Kitchen, ApartmentRoomKind::LivingRoom,
                                         ApartmentRoomKind::Bedroom, ApartmentRoomKind::Bathroom};
  const int extras = draw.below(4);  // 5-8 rooms with the hallway
  int bathrooms = 1;
  for (int k = 0; k < extras; ++k) {
    const bool bath = bathrooms < 2 && draw.chance(0.35f);
    bathrooms += bath;
    rows.push_back(bath ? ApartmentRoomKind::Bathroom : ApartmentRoomKind::Bedroom);
  }
  for (std::size_t i = rows.size(); i > 1; --i)
    std::swap(rows[i - 1], rows[static_cast<std::size_t>(draw.below(static_cast<int>(i)))]);
  // Each room into the shorter row (south first on a tie).
  std::vector<int> row_rooms[2];
  std::vector<int> widths(rows.size());
  int length[2] = {-1, -1};
  for (std::size_t i = 0; i < rows.size(); ++i) {
    int lo_w, hi_w, lo_d;
    size_of(rows[i], lo_w, hi_w, lo_d);
    widths[i] = draw.between(lo_w, hi_w);
    const int r = length[1] < length[0] ? 1 : 0;
    row_rooms[r].push_back(static_cast<int>(i));
    length[r] += widths[i] + 1;
  }
  // The shorter row's largest room takes up the difference.
  const int longer = length[1] > length[0] ? 1 : 0;
  const int slack = length[longer] - length[1 - longer];
  if (slack > 0) {
    auto& r = row_rooms[1 - longer];
    const int widest =
        *std::max_element(r.begin(), r.end(), [&](int a, int b) { return widths[a] < widths[b]; });
    widths[widest] += slack;
  }
  const int row_length = length[longer];
  int row_depth[2];
  for (int r = 0; r < 2; ++r) {
    int deepest = 0;
    for (int i : row_rooms[r]) {
      int lo_w, hi_w, lo_d;
      size_of(rows[i], lo_w, hi_w, lo_d);
      deepest = std::max(deepest, lo_d);
    }
    row_depth[r] = deepest + draw.between(0, 4);
  }
  const int hall = draw.between(5, 6);  // 1.25 or 1.5 m wide
  plan.height = 2.5f + 0.1f * static_cast<float>(draw.between(0, 5));
  plan.cells_x = row_length + 2;
  plan.cells_z = row_depth[0] + hall + row_depth[1] + 4;

  // Rooms: the hallway first, then the rows west to east.
  plan.kinds.push_back(ApartmentRoomKind::Hallway);
  const int hz0 = row_depth[0] + 2;
  plan.rects.push_back({1, hz0, 1 + row_length, hz0 + hall});
  std::vector<int> index_of(rows.size());
  for (int r = 0; r < 2; ++r) {
    int x = 1;
    const int z0 = r == 0 ? 1 : hz0 + hall + 1;
    for (int i : row_rooms[r]) {
      index_of[static_cast<std::size_t>(i)] = static_cast<int>(plan.rects.size());
      plan.kinds.push_back(rows[static_cast<std::size_t>(i)]);
      plan.rects.push_back({x, z0, x + widths[i], z0 + row_depth[r]});
      x += widths[i] + 1;
    }
  }
  // Doorways onto the hallway, 3 or 4 cells wide, at least 2 cells from a corner.
  for (std::size_t k = 1; k < plan.rects.size(); ++k) {
    const CellRect& rect = plan.rects[k];
    const int w = draw.between(3, 4);
    const int c0 = rect.x0 + 2 + draw.below(rect.width() - 4 - w + 1);
    const int wall = rect.z0 < hz0 ? rect.z1 : rect.z0 - 1;
    plan.doors.push_back({static_cast<int>(k), 0, true, wall, c0, c0 + w});
  }
  // A kitchen or living room may open onto its neighbour in the row.
  for (int r = 0; r < 2; ++r) {
    for (std::size_t j = 0; j + 1 < row_rooms[r].size(); ++j) {
      const int a = index_of[static_cast<std::size_t>(row_rooms[r][j])];
      const int b = index_of[static_cast<std::size_t>(row_rooms[r][j + 1])];
      const auto ka = plan.kinds[static_cast<std::size_t>(a)];
      const auto kb = plan.kinds[static_cast<std::size_t>(b)];
      const bool social = ka == ApartmentRoomKind::Kitchen || ka == ApartmentRoomKind::LivingRoom ||
                          kb == ApartmentRoomKind::Kitchen || kb == ApartmentRoomKind::LivingRoom;
      const bool private_room =
          ka == ApartmentRoomKind::Bathroom || kb == ApartmentRoomKind::Bathroom;
      if (!social || private_room || !draw.chance(0.5f)) continue;
      const CellRect& ra = plan.rects[static_cast<std::size_t>(a)];
      const int w = draw.between(3, 4);
      const int c0 = ra.z0 + 2 + draw.below(ra.depth() - 4 - w + 1);
      plan.doors.push_back({a, b, false, ra.x1, c0, c0 + w});
    }
  }
  // What each room's furnishing needs to know.
  for (std::size_t k = 0; k < plan.rects.size(); ++k) {
    const CellRect& rect = plan.rects[k];
    RoomPlan p;
    p.hallway = plan.kinds[k] == ApartmentRoomKind::Hallway;
    p.width = static_cast<float>(rect.width()) * kCell;
    p.depth = static_cast<float>(rect.depth()) * kCell;
    p.height = plan.height;
    for (const auto& d : plan.doors) {
      if (d.room_a == static_cast<int>(k) || d.room_b == static_cast<int>(k))
        p.openings.push_back(opening_in(rect, d));
    }
    if (rect.z0 == 1) p.exterior_walls.push_back(0);
    if (rect.x1 == plan.cells_x - 1) p.exterior_walls.push_back(1);
    if (rect.z1 == plan.cells_z - 1) p.exterior_walls.push_back(2);
    if (rect.x0 == 1) p.exterior_walls.push_back(3);
    if (p.hallway) p.entrance_wall = 3;
    p.primary = std::find(plan.kinds.begin(), plan.kinds.end(), plan.kinds[k]) ==
                plan.kinds.begin() + static_cast<long>(k);
    plan.rooms.push_back(p);
  }
  return plan;
}

// Copies model `model` of `from` (with the materials and textures its parts
// use) into `to`; returns its index there.
int copy_model(const Scene& from, int model, Scene& to) {
  Model m = from.models[static_cast<std::size_t>(model)];
  std::map<int, int> material_of, texture_of;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  for (auto& part : m.parts) {
    if (part.material < 0) continue;
    auto [it, inserted] = material_of.emplace(part.material, static_cast<int>(materials.size()));
    if (inserted) {
      Material mat = from.materials[static_cast<std::size_t>(part.material)];
      if (mat.texture >= 0) {
        auto [t, new_texture] = texture_of.emplace(mat.texture, static_cast<int>(textures.size()));
        if (new_texture) textures.push_back(from.textures[static_cast<std::size_t>(mat.texture)]);
        mat.texture = t->second;
      }
      materials.push_back(mat);
    }
    part.material = it->second;
  }
  return add_model(to, std::move(m), std::move(materials), std::move(textures));
}

// A box of the shell; `metres` > 0 gives it planar uvs in world metres for a
// texture one copy of which covers that many metres.
void add_box(Scene& scene, const std::string& name, const V& size, const V& centre, int material,
             float metres) {
  scene.models.push_back(make_box_model(size, V::Zero(), material, name));
  if (metres > 0) planar_uvs(scene.models.back().parts[0], centre, metres);
  ArchitecturePiece a;
  a.model = static_cast<int>(scene.models.size()) - 1;
  a.transform = Eigen::Translation3f(centre);
  scene.architecture.push_back(a);
}

// Floor, ceiling and the room's half of every wall around it (kHalfWall
// thick), with each doorway cut through floor to kDoorHeight. `material` and
// `metres`: floor, wall, ceiling (metres as for add_box). The wall pieces of
// a room are one model (one mesh file, its texture embedded once).
void add_room_shell(Scene& scene, const std::string& name, const RoomPlan& p, const V& origin,
                    const int (&material)[3], const float (&metres)[3]) {
  const float w = p.width, d = p.depth, h = p.height, t = kHalfWall;
  add_box(scene, name + "_floor", V(w + 2 * t, kSlab, d + 2 * t),
          origin + V(w / 2, -kSlab / 2, d / 2), material[0], metres[0]);
  add_box(scene, name + "_ceiling", V(w + 2 * t, kSlab, d + 2 * t),
          origin + V(w / 2, h + kSlab / 2, d / 2), material[2], metres[2]);
  MeshPart walls = detail::walls_with_openings(w, d, h, t, p.openings, material[1]);
  if (metres[1] > 0) planar_uvs(walls, origin, metres[1]);
  Model model;
  model.source = name + "_walls";
  model.parts.push_back(std::move(walls));
  for (const auto& q : model.parts[0].positions) model.bounds.extend(q);
  scene.models.push_back(std::move(model));
  ArchitecturePiece a;
  a.model = static_cast<int>(scene.models.size()) - 1;
  a.transform = Eigen::Translation3f(origin);
  scene.architecture.push_back(a);
}

struct Failure {
  std::string reason;
};

class Builder {
 public:
  Builder(AssetPack& pack, const ApartmentConfig& config, int attempt)
      : pack_(pack), config_(config) {
    key_ = mix(mix(mix(config.seed) ^ 0xA9A27ull) ^ static_cast<std::uint64_t>(config.floorplan)) ^
           mix(0xB1D0000ull + static_cast<std::uint64_t>(attempt));
  }
  GeneratedApartment run();

 private:
  void compose(const Plan& plan, std::vector<detail::FurnishedRoom>& rooms);
  void check(const Plan& plan);

  AssetPack& pack_;
  const ApartmentConfig& config_;
  std::uint64_t key_ = 0;
  GeneratedApartment out_;
};

GeneratedApartment Builder::run() {
  Draw draw{key_};
  const Plan plan = make_plan(draw);
  std::vector<detail::FurnishedRoom> furnished;
  for (std::size_t k = 0; k < plan.rooms.size(); ++k) {
    GenerateConfig c;
    c.type = room_type_of(plan.kinds[k]);
    c.floorplan = config_.floorplan;
    c.seed = config_.seed;
    c.max_attempts = config_.room_max_attempts;
    c.textures = config_.textures;
    RoomPlan p = plan.rooms[k];
    p.look_key = mix(key_ ^ mix(0x400 + k));
    auto room = detail::furnish_room(pack_, c, p, mix(key_ ^ mix(0x300 + k)));
    if (!room) {
      throw Failure{std::string(apartment_room_kind_name(plan.kinds[k])) + " " + std::to_string(k) +
                    ": " + room.error().message};
    }
    furnished.push_back(std::move(room).value());
  }
  compose(plan, furnished);
  check(plan);
  return std::move(out_);
}

void Builder::compose(const Plan& plan, std::vector<detail::FurnishedRoom>& rooms) {
  Scene& scene = out_.scene;
  scene.name = apartment_folder_name(config_.floorplan);
  scene.room_type = std::string(kApartmentType);
  std::map<const Asset*, int> model_of;
  std::map<std::string, int> per_category;
  for (std::size_t k = 0; k < rooms.size(); ++k) {
    const Scene& local = rooms[k].room.scene;
    const CellRect& rect = plan.rects[k];
    const V origin(static_cast<float>(rect.x0) * kCell, 0, static_cast<float>(rect.z0) * kCell);
    // The room's own shell materials (floor, wall, ceiling: the first three)
    // with their textures.
    int shell[3];
    for (int m = 0; m < 3; ++m) {
      Material mat = local.materials[static_cast<std::size_t>(m)];
      if (mat.texture >= 0) {
        scene.textures.push_back(local.textures[static_cast<std::size_t>(mat.texture)]);
        mat.texture = static_cast<int>(scene.textures.size()) - 1;
      }
      shell[m] = static_cast<int>(scene.materials.size());
      scene.materials.push_back(mat);
    }
    const std::string name =
        std::string(apartment_room_kind_name(plan.kinds[k])) + "_" + std::to_string(k);
    add_room_shell(scene, "shell_" + name, plan.rooms[k], origin, shell, rooms[k].shell_metres);
    const int first = static_cast<int>(scene.objects.size());
    for (std::size_t j = 0; j < local.objects.size(); ++j) {
      SceneObject o = local.objects[j];
      const Asset* asset = rooms[k].model_assets[static_cast<std::size_t>(o.model)];
      auto it = asset ? model_of.find(asset) : model_of.end();
      if (it == model_of.end()) {
        const int m = copy_model(local, o.model, scene);
        if (asset) model_of.emplace(asset, m);
        o.model = m;
      } else {
        o.model = it->second;
      }
      o.id = o.category + "_" + std::to_string(per_category[o.category]++);
      o.transform = Eigen::Translation3f(origin) * o.transform;
      if (o.parent >= 0) o.parent += first;
      scene.objects.push_back(o);
      out_.object_source.push_back(rooms[k].room.object_source[j]);
      out_.object_license.push_back(rooms[k].room.object_license[j]);
    }
    ApartmentRoom r;
    r.kind = plan.kinds[k];
    r.interior = {origin.x(), origin.z(), origin.x() + plan.rooms[k].width,
                  origin.z() + plan.rooms[k].depth};
    r.attempt = rooms[k].room.attempt;
    r.targets = rooms[k].room.targets;
    r.floor_style = rooms[k].room.floor_style;
    r.wall_style = rooms[k].room.wall_style;
    out_.rooms.push_back(r);
    out_.settle_steps += rooms[k].room.settle_steps;
    out_.max_settle_displacement =
        std::max(out_.max_settle_displacement, rooms[k].room.max_settle_displacement);
  }
  // Flood fill from the hallway's own start point.
  const auto& hall = rooms.front().room.scene.agent_start;
  scene.agent_start = *hall + Eigen::Vector2f(static_cast<float>(plan.rects[0].x0) * kCell,
                                              static_cast<float>(plan.rects[0].z0) * kCell);
  for (const auto& d : plan.doors) {
    ApartmentDoorway door;
    door.room_a = d.room_a;
    door.room_b = d.room_b;
    const float w0 = static_cast<float>(d.wall_cell) * kCell, w1 = w0 + kCell;
    const float c0 = static_cast<float>(d.c0) * kCell, c1 = static_cast<float>(d.c1) * kCell;
    door.opening = d.along_x ? FloorRect{c0, w0, c1, w1} : FloorRect{w0, c0, w1, c1};
    out_.doorways.push_back(door);
  }
  scene.compute_bounds();
  out_.width = static_cast<float>(plan.cells_x) * kCell;
  out_.depth = static_cast<float>(plan.cells_z) * kCell;
  out_.height = plan.height;
  out_.doorway_height = kDoorHeight;
}

// Every capsule-sized spot of free floor in every room and both mouths of
// every doorway must be reachable from the hallway.
void Builder::check(const Plan& plan) {
  WorldOptions options;
  auto world = make_world(out_.scene, options);
  if (!world) throw Failure{world.error().message};
  const World& w = **world;
  out_.positions = w.graph.position_count();
  for (std::size_t k = 0; k < plan.rects.size(); ++k) {
    const CellRect& r = plan.rects[k];
    for (int ix = r.x0 + 1; ix < r.x1; ++ix) {
      for (int iz = r.z0 + 1; iz < r.z1; ++iz) {
        if (w.graph.position_index(ix, iz) >= 0) continue;
        const float x = static_cast<float>(ix) * kCell, z = static_cast<float>(iz) * kCell;
        const auto floor = w.physics.ray_cast(V(x, 1.7f, z), V(x, -0.05f, z));
        if (!floor || floor->point.y() > 0.03f) continue;
        if (w.physics.capsule_fits(V(x, 0, z))) {
          char where[96];
          std::snprintf(where, sizeof where, "free floor at (%.2f, %.2f) in the %s is cut off", x,
                        z, std::string(apartment_room_kind_name(plan.kinds[k])).c_str());
          throw Failure{where};
        }
      }
    }
  }
  for (const auto& d : plan.doors) {
    const int mid = (d.c0 + d.c1) / 2;
    for (int side = 0; side < 2; ++side) {
      const int across = d.wall_cell + side;
      const bool ok = d.along_x ? w.graph.position_index(mid, across) >= 0
                                : w.graph.position_index(across, mid) >= 0;
      if (!ok) throw Failure{"a doorway is blocked"};
    }
  }
  // Every target of the apartment's set, seen from the whole apartment (the
  // rooms checked theirs from inside; this also counts views through doorways).
  for (const auto target : target_set_of_room_type(kApartmentType).categories) {
    auto v = detail::target_visibility(w, out_.scene, target);
    if (!v) throw Failure{v.error().message};
    out_.targets.push_back(*v);
  }
}

}  // namespace

std::string_view apartment_split(int floorplan) {
  if (floorplan <= 60) return "train";
  return floorplan <= 75 ? "val" : "test";
}

std::string apartment_folder_name(int floorplan) {
  char number[8];
  std::snprintf(number, sizeof number, "%02d", floorplan);
  return std::string(kApartmentType) + "_" + number;
}

std::string_view apartment_room_kind_name(ApartmentRoomKind kind) {
  static constexpr std::string_view kNames[] = {"kitchen", "living_room", "bedroom", "bathroom",
                                                "hallway"};
  return kNames[static_cast<int>(kind)];
}

float GeneratedApartment::floor_area() const {
  float area = 0;
  for (const auto& r : rooms)
    area += (r.interior.x1 - r.interior.x0) * (r.interior.z1 - r.interior.z0);
  return area;
}

Expected<GeneratedApartment> generate_apartment(AssetPack& pack, const ApartmentConfig& config) {
  const std::string name = apartment_folder_name(config.floorplan);
  if (config.floorplan < 1 || config.floorplan > kApartmentFloorplans) {
    return make_error(name, "floorplan must be in 1-" + std::to_string(kApartmentFloorplans));
  }
  std::string last;
  for (int attempt = 0; attempt < config.max_attempts; ++attempt) {
    Builder builder(pack, config, attempt);
    GeneratedApartment apartment;
    try {
      apartment = builder.run();
    } catch (const Failure& f) {
      last = f.reason;
      continue;
    }
    if (const std::string problem = detail::rest_problem(apartment.scene); !problem.empty()) {
      last = problem;
      continue;
    }
    apartment.pack = pack.name();
    apartment.split = apartment_split(config.floorplan);
    apartment.floorplan = config.floorplan;
    apartment.seed = config.seed;
    apartment.attempt = attempt;
    return apartment;
  }
  return make_error(name, "no plan passed the checks in " + std::to_string(config.max_attempts) +
                              " attempts (last: " + last + ")");
}

Expected<std::string> write_apartment(const GeneratedApartment& apartment,
                                      const std::string& parent) {
  auto rect = [](const FloorRect& r) { return nlohmann::json{r.x0, r.z0, r.x1, r.z1}; };
  nlohmann::json rooms = nlohmann::json::array();
  for (const auto& r : apartment.rooms) {
    nlohmann::json targets = nlohmann::json::object();
    for (const auto& t : r.targets)
      targets[t.category] = {{"instances", t.instances}, {"states_seeing", t.states_seeing}};
    rooms.push_back({{"room_type", apartment_room_kind_name(r.kind)},
                     {"interior_m", rect(r.interior)},
                     {"attempt", r.attempt},
                     {"floor_texture", r.floor_style},
                     {"wall_texture", r.wall_style},
                     {"targets", targets}});
  }
  nlohmann::json targets = nlohmann::json::object();
  for (const auto& t : apartment.targets)
    targets[t.category] = {{"instances", t.instances}, {"states_seeing", t.states_seeing}};
  nlohmann::json doorways = nlohmann::json::array();
  for (const auto& d : apartment.doorways)
    doorways.push_back({{"rooms", {d.room_a, d.room_b}}, {"opening_m", rect(d.opening)}});
  nlohmann::json meta = {{"generator", "datnav gen-scenes"},
                         {"room_type", kApartmentType},
                         {"seed", apartment.seed},
                         {"floorplan", apartment.floorplan},
                         {"split", apartment.split},
                         {"pack", apartment.pack},
                         {"attempt", apartment.attempt},
                         {"outer_size_m", {apartment.width, apartment.depth}},
                         {"floor_area_m2", apartment.floor_area()},
                         {"ceiling_height_m", apartment.height},
                         {"doorway_height_m", apartment.doorway_height},
                         {"rooms", rooms},
                         {"doorways", doorways},
                         {"target_set", target_set_of_room_type(kApartmentType).name},
                         {"targets", targets},
                         {"triangles", apartment.scene.triangle_count()},
                         {"reachable_positions", apartment.positions},
                         {"settle_steps", apartment.settle_steps},
                         {"max_settle_displacement_m", apartment.max_settle_displacement}};
  std::map<std::string, std::string> credits;
  for (std::size_t i = 0; i < apartment.object_source.size(); ++i)
    credits[apartment.object_source[i]] = apartment.object_license[i];
  nlohmann::json attribution = nlohmann::json::array();
  attribution.push_back(
      {{"source", "datnav apartment shell (floors, walls, ceilings)"}, {"license", "CC0-1.0"}});
  for (const auto& [source, license] : credits)
    attribution.push_back({{"source", source}, {"license", license}});
  SceneFolderExtras extras{apartment.object_source, apartment.object_license, meta.dump(),
                           attribution.dump()};
  return detail::write_scene_atomically(apartment.scene, parent, extras);
}

}  // namespace datnav::scenes
