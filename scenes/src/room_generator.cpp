#include "datnav/scenes/room_generator.h"
#include "datnav/base/random.h"
#include "room_furnishing.h"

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

namespace {

namespace fs = std::filesystem;
using detail::RoomPlan;
using V = Eigen::Vector3f;

constexpr float kGrid = 0.25f;
constexpr float kAgentRadius = 0.2f;
constexpr float kGap = 0.02f;  // between pieces of furniture, m

constexpr auto mix = splitmix64;  // datnav/base/random.h

struct Rng {
  std::uint64_t key = 0;
  std::uint64_t counter = 0;
  std::uint64_t next() { return mix(key ^ mix(++counter)); }
  float uniform() { return static_cast<float>(next() >> 40) * (1.0f / 16777216.0f); }
  float range(float a, float b) { return a + (b - a) * uniform(); }
  int below(int n) {
    return n <= 1 ? 0 : static_cast<int>((next() >> 33) % static_cast<std::uint64_t>(n));
  }
  bool chance(float p) { return uniform() < p; }
  // A multiple of `step` in [a, b].
  float grid(float a, float b, float step) {
    const int n = static_cast<int>(std::floor((b - a) / step + 1e-4f));
    return a + step * static_cast<float>(below(n + 1));
  }
  template <class T>
  void shuffle(std::vector<T>& v) {
    for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[below(static_cast<int>(i))]);
  }
};

struct Rect {
  float x0 = 0, z0 = 0, x1 = 0, z1 = 0;
  bool overlaps(const Rect& o, float gap) const {
    return x0 < o.x1 + gap && o.x0 < x1 + gap && z0 < o.z1 + gap && o.z0 < z1 + gap;
  }
  float distance(float x, float z) const {
    const float dx = std::max({x0 - x, 0.0f, x - x1});
    const float dz = std::max({z0 - z, 0.0f, z - z1});
    return std::sqrt(dx * dx + dz * dz);
  }
};

// Opening: the floor and wall in front of an apartment's doorway, kept clear
// of furniture and of wall-mounted things alike.
enum class Mode { Floor, Flat, Mounted, Reserved, Opening };

struct Block {
  Rect rect;
  float y0 = 0, y1 = 0;
  Mode mode = Mode::Floor;
};

struct Failure {
  std::string reason;
};

// One attempt at laying out a room.
class Layout {
 public:
  Layout(AssetPack& pack, const GenerateConfig& config, int attempt)
      : pack_(pack), config_(config) {
    rng_.key = mix(mix(mix(config.seed) ^ (0x100u + static_cast<unsigned>(config.type))) ^
                   static_cast<std::uint64_t>(config.floorplan)) ^
               mix(0xA77E0000ull + static_cast<std::uint64_t>(attempt));
  }
  // One room of an apartment: its size and openings come from `plan`, its
  // random stream from `key` (the apartment's seed, floorplan, room and attempt).
  Layout(AssetPack& pack, const GenerateConfig& config, const RoomPlan& plan, std::uint64_t key)
      : pack_(pack), config_(config), plan_(&plan) {
    rng_.key = key;
  }

  // Asset of each scene model placed from the pack (nullptr for the shell).
  std::vector<const Asset*> model_assets() const {
    std::vector<const Asset*> out(scene_models_, nullptr);
    for (const auto& [a, model] : model_of_) out[static_cast<std::size_t>(model)] = a;
    return out;
  }

  Expected<GeneratedRoom> run();
  // Metres one copy of the texture of shell material `material` covers, or 0
  // when it is plain.
  float shell_metres(int material) const {
    const auto it = shell_metres_.find(material);
    return it == shell_metres_.end() ? 0.0f : it->second;
  }

 private:
  // --- placement primitives ---
  const Asset* asset(const std::string& kind, int variant = -1);
  int variant_of(const std::string& kind) {
    auto it = variants_.find(kind);
    if (it == variants_.end()) it = variants_.emplace(kind, rng_.below(pack_.variants(kind))).first;
    return it->second;
  }
  Rect footprint(const Asset& a, float cx, float cz, int yaw) const {
    const V s = a.size();
    const bool swapped = yaw == 90 || yaw == 270;
    const float hx = (swapped ? s.z() : s.x()) / 2, hz = (swapped ? s.x() : s.z()) / 2;
    return {cx - hx, cz - hz, cx + hx, cz + hz};
  }
  bool free_floor_connected(const std::vector<Block>& blocks) const;
  // Whether a thing with footprint `r` from y0 to y1 fits in the room beside
  // what is placed (as place_at tests it).
  bool clear_at(const Rect& r, float y0, float y1, Mode mode) const;
  int add_object(const Asset& a, const V& position, int yaw, bool is_static, int parent);
  int place_at(const std::string& kind, float cx, float cz, int yaw, float y0, Mode mode,
               int variant = -1);
  // Against wall w (0: z = 0, 1: x = W, 2: z = D, 3: x = 0), centred at s along it.
  int place_wall(const std::string& kind, int wall, float s, float y0 = 0, Mode mode = Mode::Floor,
                 int variant = -1);
  int place_wall_random(const std::string& kind, int tries = 30, float y0 = 0,
                        Mode mode = Mode::Floor, int variant = -1);
  int place_free(const std::string& kind, int tries = 40, Mode mode = Mode::Floor);
  // Small object dropped on one of `receptacles`; dynamic unless is_static.
  int place_on(const std::string& kind, const std::vector<int>& receptacles, bool is_static = false,
               int tries = 40);
  void need(int object, const std::string& what) {
    if (object < 0) throw Failure{"could not place " + what};
  }
  float wall_length(int wall) const { return wall % 2 == 0 ? width_ : depth_; }
  static int wall_yaw(int wall) {
    static constexpr int kYaw[4] = {0, 270, 180, 90};
    return kYaw[wall];
  }
  void wall_point(int wall, float s, float offset, float& x, float& z) const {
    switch (wall) {
      case 0:
        x = s, z = offset;
        break;
      case 1:
        x = width_ - offset, z = s;
        break;
      case 2:
        x = s, z = depth_ - offset;
        break;
      default:
        x = offset, z = s;
        break;
    }
  }

  // --- room parts ---
  int shell_material(const char* name, float r, float g, float b);
  void texture_shell(int floor_mat, int wall_mat);
  void box_shell(int floor_mat, int wall_mat, int ceiling_mat);
  // A box of the shell (architecture) centred at `centre`, world uvs where its
  // material is textured.
  void shell_piece(const std::string& name, const V& size, const V& centre, int material);
  // World point `offset` m into the room from wall w's inner face (negative:
  // outside), at s along the wall and y up; and the world size of a box
  // `along` the wall, `across` it.
  V wall_frame(int wall, float s, float offset, float y) const {
    float x, z;
    wall_point(wall, s, offset, x, z);
    return V(x, y, z);
  }
  static V wall_size(int wall, float along, float hy, float across) {
    return wall % 2 == 0 ? V(along, hy, across) : V(across, hy, along);
  }
  // A single room's door or window as an opening (apartments keep theirs).
  bool open_door() const { return !plan_ && config_.doors == DoorStyle::Opening; }
  bool open_window() const { return !plan_ && config_.windows == WindowStyle::Opening; }
  void door_opening(const Asset& door);
  void window_opening(int wall, float s, float y);
  void open_walls();
  void shell();
  void apartment_shell();
  void hallway();
  void kitchen();
  void living_room();
  void bedroom();
  void bathroom();
  void robothor_objects();
  int desk_corner(std::vector<int>& surfaces);
  void build_physics();
  void settle(GeneratedRoom& room);
  void check(GeneratedRoom& room);

  AssetPack& pack_;
  const GenerateConfig& config_;
  const RoomPlan* plan_ = nullptr;  // set for a room of an apartment
  std::size_t scene_models_ = 0;    // scene_.models.size() when run() finished
  Rng rng_;
  std::map<int, float> shell_metres_;  // textured shell material -> metres one texture covers
  std::string floor_style_, wall_style_;
  float width_ = 0, depth_ = 0, height_ = 0;
  int door_wall_ = 0;
  float door_s_ = 0;
  int floor_mat_ = 0, wall_mat_ = 0, ceiling_mat_ = 0;
  std::vector<detail::WallOpening> openings_;  // cut into the walls by open_walls()
  RoomOpening door_, window_;
  Rect stub_;  // interior of the door's corridor stub, world; empty without one
  Scene scene_;
  std::vector<std::string> source_, license_;
  std::vector<int> yaw_;  // per object, degrees
  std::vector<Block> blocks_;
  std::map<const Asset*, int> model_of_;
  std::map<std::string, int> variants_;
  std::optional<PhysicsWorld> statics_;  // static geometry, for dropping small objects
  std::vector<Block> small_;             // footprints of small objects, by surface height
  // Set by the room-type layouts for robothor_objects(): where small objects
  // may go (kitchen: counters and table; living room: tables and shelf;
  // bedroom: night stands and desk; bathroom: sink and toilet) and the counters.
  std::vector<int> surfaces_, counters_;
  std::vector<std::string> required_;  // RoboTHOR targets check() must find visible
};

const Asset* Layout::asset(const std::string& kind, int variant) {
  auto a = pack_.get(kind, variant < 0 ? variant_of(kind) : variant);
  if (!a) throw a.error();
  return *a;
}

bool Layout::free_floor_connected(const std::vector<Block>& blocks) const {
  const int nx = static_cast<int>(std::lround(width_ / kGrid));
  const int nz = static_cast<int>(std::lround(depth_ / kGrid));
  std::vector<std::uint8_t> free((nx + 1) * (nz + 1), 0);
  int total = 0, first = -1;
  for (int ix = 1; ix < nx; ++ix) {
    for (int iz = 1; iz < nz; ++iz) {
      const float x = ix * kGrid, z = iz * kGrid;
      bool ok = true;
      for (const auto& b : blocks) {
        if (b.mode == Mode::Floor && b.rect.distance(x, z) < kAgentRadius + 0.03f) {
          ok = false;
          break;
        }
      }
      if (ok) {
        free[ix * (nz + 1) + iz] = 1;
        ++total;
        if (first < 0) first = ix * (nz + 1) + iz;
      }
    }
  }
  if (total < 4) return false;
  std::vector<int> stack = {first};
  free[first] = 2;
  int seen = 1;
  while (!stack.empty()) {
    const int c = stack.back();
    stack.pop_back();
    const int ix = c / (nz + 1), iz = c % (nz + 1);
    const int nb[4][2] = {{ix + 1, iz}, {ix - 1, iz}, {ix, iz + 1}, {ix, iz - 1}};
    for (const auto& n : nb) {
      if (n[0] < 0 || n[0] > nx || n[1] < 0 || n[1] > nz) continue;
      const int k = n[0] * (nz + 1) + n[1];
      if (free[k] == 1) {
        free[k] = 2;
        ++seen;
        stack.push_back(k);
      }
    }
  }
  return seen == total;
}

int Layout::add_object(const Asset& a, const V& position, int yaw, bool is_static, int parent) {
  auto [it, inserted] = model_of_.emplace(&a, -1);
  if (inserted && config_.textures) {
    it->second = add_model(scene_, a.geometry.model, a.geometry.materials, a.geometry.textures);
  } else if (inserted) {
    ImportedModel plain = a.geometry;
    fold_textures(plain);
    it->second = add_model(scene_, std::move(plain.model), std::move(plain.materials), {});
  }
  int count = 0;
  for (const auto& o : scene_.objects) count += o.category == a.category;
  SceneObject o;
  o.id = a.category + "_" + std::to_string(count);
  o.category = a.category;
  o.model = it->second;
  o.transform = Eigen::Translation3f(position) *
                Eigen::AngleAxisf(static_cast<float>(yaw) * float(M_PI) / 180.0f, V::UnitY());
  o.is_static = is_static;
  o.parent = parent;
  scene_.objects.push_back(o);
  source_.push_back(a.source);
  license_.push_back(a.license);
  yaw_.push_back(yaw);
  return static_cast<int>(scene_.objects.size()) - 1;
}

int Layout::place_at(const std::string& kind, float cx, float cz, int yaw, float y0, Mode mode,
                     int variant) {
  const Asset* a = asset(kind, variant);
  const Rect r = footprint(*a, cx, cz, yaw);
  const float y1 = y0 + a->size().y();
  if (!clear_at(r, y0, y1, mode)) return -1;
  Block block{r, y0, y1, mode};
  if (mode == Mode::Floor) {
    blocks_.push_back(block);
    const bool ok = free_floor_connected(blocks_);
    blocks_.pop_back();
    if (!ok) return -1;
  }
  blocks_.push_back(block);
  return add_object(*a, V(cx, y0, cz), yaw, true, -1);
}

bool Layout::clear_at(const Rect& r, float y0, float y1, Mode mode) const {
  constexpr float eps = 1e-3f;
  if (r.x0 < -eps || r.z0 < -eps || r.x1 > width_ + eps || r.z1 > depth_ + eps) return false;
  if (y1 > height_ - 0.05f) return false;
  for (const auto& b : blocks_) {
    if (mode == Mode::Flat || b.mode == Mode::Flat) {
      if (mode == Mode::Flat && b.mode == Mode::Flat && r.overlaps(b.rect, kGap)) return false;
      continue;
    }
    if (b.mode == Mode::Reserved && mode == Mode::Mounted) continue;
    if (r.overlaps(b.rect, kGap) && y0 < b.y1 && b.y0 < y1) return false;
  }
  return true;
}

int Layout::place_wall(const std::string& kind, int wall, float s, float y0, Mode mode,
                       int variant) {
  const Asset* a = asset(kind, variant);
  const float d = a->size().z();
  float x, z;
  wall_point(wall, s, d / 2 + 0.001f, x, z);
  return place_at(kind, x, z, wall_yaw(wall), y0, mode, variant);
}

int Layout::place_wall_random(const std::string& kind, int tries, float y0, Mode mode,
                              int variant) {
  const Asset* a = asset(kind, variant);
  const float w = a->size().x();
  for (int t = 0; t < tries; ++t) {
    const int wall = rng_.below(4);
    const float len = wall_length(wall);
    if (w > len - 0.1f) continue;
    // Corners are as likely as anywhere else.
    const float s = rng_.chance(0.3f) ? (rng_.chance(0.5f) ? w / 2 + 0.01f : len - w / 2 - 0.01f)
                                      : rng_.range(w / 2, len - w / 2);
    const int placed = place_wall(kind, wall, s, y0, mode, variant);
    if (placed >= 0) return placed;
  }
  return -1;
}

int Layout::place_free(const std::string& kind, int tries, Mode mode) {
  const Asset* a = asset(kind);
  for (int t = 0; t < tries; ++t) {
    const int yaw = 90 * rng_.below(4);
    const float r = 0.5f * std::max(a->size().x(), a->size().z());
    if (!(width_ - 2 * r - 0.8f > 0) || !(depth_ - 2 * r - 0.8f > 0)) return -1;
    const float x = rng_.range(r + 0.4f, width_ - r - 0.4f);
    const float z = rng_.range(r + 0.4f, depth_ - r - 0.4f);
    const int placed = place_at(kind, x, z, yaw, 0, mode);
    if (placed >= 0) return placed;
  }
  return -1;
}

void Layout::build_physics() {
  Scene statics = scene_;
  statics.objects.erase(std::remove_if(statics.objects.begin(), statics.objects.end(),
                                       [](const SceneObject& o) { return !o.is_static; }),
                        statics.objects.end());
  // Keep indices: every object placed so far is static (small ones come after).
  statics.compute_bounds();
  auto world = PhysicsWorld::build(statics, AgentBody{});
  if (!world) throw world.error();
  statics_.emplace(std::move(world).value());
}

int Layout::place_on(const std::string& kind, const std::vector<int>& receptacles, bool is_static,
                     int tries) {
  if (receptacles.empty()) return -1;
  if (!statics_) build_physics();
  const Asset* a = asset(kind);
  const V size = a->size();
  for (int t = 0; t < tries; ++t) {
    const int parent = receptacles[rng_.below(static_cast<int>(receptacles.size()))];
    if (parent < 0) continue;
    const SceneObject& p = scene_.objects[parent];
    const Eigen::AlignedBox3f& pb = p.world_bounds;
    const int yaw = (yaw_[parent] + (rng_.chance(0.3f) ? 90 * rng_.below(4) : 0)) % 360;
    const bool swapped = yaw == 90 || yaw == 270;
    const float hx = (swapped ? size.z() : size.x()) / 2 + 0.02f;
    const float hz = (swapped ? size.x() : size.z()) / 2 + 0.02f;
    if (pb.min().x() + hx > pb.max().x() - hx || pb.min().z() + hz > pb.max().z() - hz) continue;
    const float x = rng_.range(pb.min().x() + hx, pb.max().x() - hx);
    const float z = rng_.range(pb.min().z() + hz, pb.max().z() - hz);
    // The support must be the receptacle itself under the centre and all four
    // corners, and flat; nothing may hang over the object.
    float top = -1e9f, bottom = 1e9f;
    bool ok = true;
    const float cx[5] = {0, -0.8f, 0.8f, -0.8f, 0.8f}, cz[5] = {0, -0.8f, -0.8f, 0.8f, 0.8f};
    for (int k = 0; k < 5 && ok; ++k) {
      const float px = x + cx[k] * (hx - 0.02f), pz = z + cz[k] * (hz - 0.02f);
      const auto hit = statics_->ray_cast(V(px, pb.max().y() + 0.5f, pz), V(px, pb.min().y(), pz));
      if (!hit || hit->object != parent || hit->normal.y() < 0.9f) {
        ok = false;
      } else {
        top = std::max(top, hit->point.y());
        bottom = std::min(bottom, hit->point.y());
      }
    }
    if (!ok || top - bottom > 0.02f) continue;
    if (statics_->ray_cast(V(x, top + 0.01f, z), V(x, top + size.y() + 0.05f, z))) continue;
    const Rect r{x - hx + 0.02f, z - hz + 0.02f, x + hx - 0.02f, z + hz - 0.02f};
    const float y0 = top + (is_static ? 0.0f : 0.002f), y1 = y0 + size.y();
    bool clear = true;
    for (const auto& b : small_) {
      if (r.overlaps(b.rect, kGap) && y0 < b.y1 && b.y0 < y1) clear = false;
    }
    // Also clear of furniture standing next to the receptacle.
    for (const auto& b : blocks_) {
      if (b.mode == Mode::Floor && r.overlaps(b.rect, 0) && y0 < b.y1 && b.y0 < y1 &&
          !b.rect.overlaps(Rect{pb.min().x(), pb.min().z(), pb.max().x(), pb.max().z()}, -0.01f)) {
        clear = false;
      }
    }
    if (!clear) continue;
    small_.push_back({r, y0, y1, Mode::Floor});
    const int object = add_object(*a, V(x, y0, z), yaw, is_static, parent);
    scene_.objects[object].world_bounds = Eigen::AlignedBox3f(V(r.x0, y0, r.z0), V(r.x1, y1, r.z1));
    return object;
  }
  return -1;
}

// ------------------------------------------------------------------ rooms --

struct Palette {
  float r, g, b;
};
constexpr Palette kFloors[] = {{0.55f, 0.40f, 0.26f}, {0.70f, 0.55f, 0.38f}, {0.42f, 0.30f, 0.20f},
                               {0.62f, 0.62f, 0.60f}, {0.80f, 0.78f, 0.72f}, {0.35f, 0.36f, 0.40f},
                               {0.72f, 0.60f, 0.50f}, {0.50f, 0.52f, 0.45f}};
constexpr Palette kWalls[] = {{0.90f, 0.88f, 0.82f}, {0.85f, 0.87f, 0.90f}, {0.80f, 0.86f, 0.78f},
                              {0.92f, 0.84f, 0.74f}, {0.78f, 0.80f, 0.85f}, {0.95f, 0.93f, 0.90f},
                              {0.86f, 0.78f, 0.80f}, {0.70f, 0.76f, 0.80f}};

int Layout::shell_material(const char* name, float r, float g, float b) {
  Material m;
  m.name = name;
  const float j = rng_.range(0.92f, 1.05f);
  m.base_color = {std::min(1.0f, r * j), std::min(1.0f, g * j), std::min(1.0f, b * j), 1};
  scene_.materials.push_back(m);
  return static_cast<int>(scene_.materials.size()) - 1;
}

// Floor and wall textures of a room: a style by room type and a texture in
// the material's colour (the layout's palette draw), the style and the
// texture's key drawn from a stream of their own, keyed by (seed, room type,
// floorplan) for a single room and by the plan's look_key for a room of an
// apartment, so that the layout's draws, and with them the layout, are the
// same with textures on and off. The material's colour moves into the
// texture. A hallway takes the living rooms' and bedrooms' styles.
void Layout::texture_shell(int floor_mat, int wall_mat) {
  Rng look;
  look.key = plan_ ? plan_->look_key
                   : mix(mix(mix(config_.seed) ^ (0x200u + static_cast<unsigned>(config_.type))) ^
                         static_cast<std::uint64_t>(config_.floorplan));
  using S = ShellStyle;
  S floor = S::Planks, wall = S::Paint;
  const float f = look.uniform(), w = look.uniform();
  switch (plan_ && plan_->hallway ? RoomType::LivingRoom : config_.type) {
    case RoomType::Bathroom:
      floor = f < 0.7f ? S::Tiles : S::Planks;
      wall = w < 0.6f ? S::Tiles : S::Paint;
      break;
    case RoomType::Kitchen:
      floor = f < 0.5f ? S::Tiles : S::Planks;
      wall = w < 0.7f ? S::Paint : (w < 0.85f ? S::Tiles : S::Wallpaper);
      break;
    default:
      floor = f < 0.75f ? S::Planks : S::Tiles;
      wall = w < 0.6f ? S::Paint : S::Wallpaper;
      break;
  }
  for (const auto& [material, style] : {std::pair{floor_mat, floor}, std::pair{wall_mat, wall}}) {
    Material& m = scene_.materials[static_cast<std::size_t>(material)];
    ShellTexture t = make_shell_texture(style, m.base_color.head<3>(), look.next());
    m.texture = static_cast<int>(scene_.textures.size());
    m.base_color = {1, 1, 1, 1};
    scene_.textures.push_back(std::move(t.texture));
    shell_metres_[material] = t.metres;
  }
  floor_style_ = shell_style_name(floor);
  wall_style_ = shell_style_name(wall);
}

void Layout::shell_piece(const std::string& name, const V& size, const V& centre, int material) {
  scene_.models.push_back(make_box_model(size, V::Zero(), material, "shell_" + name));
  if (const auto it = shell_metres_.find(material); it != shell_metres_.end())
    planar_uvs(scene_.models.back().parts[0], centre, it->second);
  ArchitecturePiece a;
  a.model = static_cast<int>(scene_.models.size()) - 1;
  a.transform = Eigen::Translation3f(centre);
  scene_.architecture.push_back(a);
}

// Floor, ceiling and (unless a door or window opens) four closed walls 0.1 m
// thick around the interior; open_walls() builds walls with openings later.
void Layout::box_shell(int floor_mat, int wall_mat, int ceiling_mat) {
  const float t = kRoomWallThickness;
  const auto piece = [&](const char* name, const V& size, const V& centre, int material) {
    shell_piece(name, size, centre, material);
  };
  const float w = width_, d = depth_, h = height_;
  piece("floor", V(w + 2 * t, t, d + 2 * t), V(w / 2, -t / 2, d / 2), floor_mat);
  piece("ceiling", V(w + 2 * t, t, d + 2 * t), V(w / 2, h + t / 2, d / 2), ceiling_mat);
  if (open_door() || open_window()) return;
  piece("wall_south", V(w + 2 * t, h, t), V(w / 2, h / 2, -t / 2), wall_mat);
  piece("wall_north", V(w + 2 * t, h, t), V(w / 2, h / 2, d + t / 2), wall_mat);
  piece("wall_west", V(t, h, d), V(-t / 2, h / 2, d / 2), wall_mat);
  piece("wall_east", V(t, h, d), V(w + t / 2, h / 2, d / 2), wall_mat);
}

void Layout::shell() {
  float lo_w, hi_w, lo_d, hi_d;
  switch (config_.type) {
    case RoomType::Kitchen:
      lo_w = 3.5f, hi_w = 6.0f, lo_d = 3.5f, hi_d = 6.5f;
      break;
    case RoomType::LivingRoom:
      lo_w = 4.5f, hi_w = 9.0f, lo_d = 4.0f, hi_d = 8.0f;
      break;
    case RoomType::Bedroom:
      lo_w = 3.5f, hi_w = 5.5f, lo_d = 3.5f, hi_d = 6.0f;
      break;
    default:
      lo_w = 2.25f, hi_w = 3.75f, lo_d = 2.5f, hi_d = 4.0f;
      break;
  }
  width_ = rng_.grid(lo_w, hi_w, kGrid);
  depth_ = rng_.grid(lo_d, hi_d, kGrid);
  height_ = rng_.grid(2.5f, 3.0f, 0.1f);
  const Palette& floor = kFloors[rng_.below(std::size(kFloors))];
  const int floor_mat = shell_material("floor", floor.r, floor.g, floor.b);
  const Palette& wall = kWalls[rng_.below(std::size(kWalls))];
  const int wall_mat = shell_material("wall", wall.r, wall.g, wall.b);
  const int ceiling_mat = shell_material("ceiling", 0.95f, 0.95f, 0.93f);
  if (config_.textures) texture_shell(floor_mat, wall_mat);
  floor_mat_ = floor_mat, wall_mat_ = wall_mat, ceiling_mat_ = ceiling_mat;
  box_shell(floor_mat, wall_mat, ceiling_mat);

  // Door (a panel, or an opening onto a corridor stub) with free floor in
  // front of it, a light switch beside it.
  door_wall_ = rng_.below(4);
  const float len = wall_length(door_wall_);
  door_s_ = rng_.range(0.7f, len - 0.7f);
  if (open_door()) {
    door_opening(*asset("Door"));
  } else {
    need(place_wall("Door", door_wall_, door_s_, 0, Mode::Mounted), "the door");
  }
  {
    float x, z;
    wall_point(door_wall_, door_s_, 0.5f, x, z);
    const Rect r{x - 0.5f, z - 0.5f, x + 0.5f, z + 0.5f};
    blocks_.push_back({r, 0, 2.2f, Mode::Reserved});
    scene_.agent_start =
        Eigen::Vector2f(std::round(x / kGrid) * kGrid, std::round(z / kGrid) * kGrid);
  }
  const float side = rng_.chance(0.5f) ? 1.0f : -1.0f;
  int sw = place_wall("LightSwitch", door_wall_, door_s_ + side * 0.65f, 1.15f, Mode::Mounted);
  if (sw < 0)
    sw = place_wall("LightSwitch", door_wall_, door_s_ - side * 0.65f, 1.15f, Mode::Mounted);
  need(sw, "the light switch");
  // A window on another wall (bathrooms: high up).
  const int window_wall = (door_wall_ + 1 + rng_.below(3)) % 4;
  const float wlen = wall_length(window_wall);
  const float y = config_.type == RoomType::Bathroom ? 1.4f : 0.95f;
  if (wlen > 1.8f) {
    const float s = rng_.range(0.9f, wlen - 0.9f);
    if (open_window()) {
      window_opening(window_wall, s, y);
    } else {
      place_wall("Window", window_wall, s, y, Mode::Mounted);
    }
  }
  if (open_door() || open_window()) open_walls();
}

// The door as an opening kRoomDoorWidth wide centred on the grid line nearest
// the drawn spot (so the capsule passes it on that line with 0.25 m to each
// jamb), kept clear of wall-mounted things like the panel it replaces, onto
// a corridor stub: floor, ceiling, two side walls and an end wall outside the
// room, in the room's shell materials, and the door panel (the "Door" object)
// closing its far end, facing the room.
void Layout::door_opening(const Asset& door) {
  const float len = wall_length(door_wall_), t = kRoomWallThickness;
  door_s_ = std::clamp(std::round(door_s_ / kGrid) * kGrid, 3 * kGrid, len - 3 * kGrid);
  const int wall = door_wall_;
  const float s = door_s_, half = kRoomDoorWidth / 2;
  door_ = {wall, s - half, s + half, 0, kRoomDoorHeight};
  openings_.push_back({wall, s - half, s + half, 0, kRoomDoorHeight});
  {
    const V c = wall_frame(wall, s, 0.02f, 0);
    const V size = wall_size(wall, kRoomDoorWidth + 0.1f, 0, 0.04f);
    blocks_.push_back(
        {{c.x() - size.x() / 2, c.z() - size.z() / 2, c.x() + size.x() / 2, c.z() + size.z() / 2},
         0,
         kRoomDoorHeight,
         Mode::Mounted});
  }
  const V panel = door.size();
  const float inner = std::max(kRoomDoorStubWidth, panel.x() + 0.1f);
  const float stub_h = std::min(height_, std::max(kRoomDoorHeight + 0.2f, panel.y() + 0.15f));
  const float depth = kRoomDoorStubDepth;
  const float mid = -(t + depth / 2);  // offsets of the stub's interior, m into the room
  const float outer = inner + 2 * t;
  shell_piece("stub_floor", wall_size(wall, outer, t, depth + t),
              wall_frame(wall, s, -(t + (depth + t) / 2), -t / 2), floor_mat_);
  shell_piece("stub_ceiling", wall_size(wall, outer, t, depth + t),
              wall_frame(wall, s, -(t + (depth + t) / 2), stub_h + t / 2), ceiling_mat_);
  for (const float side : {-1.0f, 1.0f}) {
    shell_piece(side < 0 ? "stub_wall_a" : "stub_wall_b", wall_size(wall, t, stub_h, depth),
                wall_frame(wall, s + side * (inner + t) / 2, mid, stub_h / 2), wall_mat_);
  }
  shell_piece("stub_end", wall_size(wall, outer, stub_h, t),
              wall_frame(wall, s, -(t + depth + t / 2), stub_h / 2), wall_mat_);
  add_object(door, wall_frame(wall, s, -(t + depth) + panel.z() / 2 + 0.001f, 0), wall_yaw(wall),
             true, -1);
  const V a = wall_frame(wall, s - inner / 2, 0, 0),
          b = wall_frame(wall, s + inner / 2, -(t + depth), 0);
  stub_ = {std::min(a.x(), b.x()), std::min(a.z(), b.z()), std::max(a.x(), b.x()),
           std::max(a.z(), b.z())};
}

// The window as an opening the size of the pack's window at height y (when
// a panel of that size would fit there), framed by a generated "Window"
// object, with the outdoor backdrop beyond it.
void Layout::window_opening(int wall, float s, float y) {
  const Asset* a = asset("Window");
  const float ow = a->size().x(), oh = std::min(a->size().y(), height_ - 0.2f - y);
  if (oh < 0.4f) return;
  const V c = wall_frame(wall, s, 0.03f, 0);
  const V size = wall_size(wall, ow, 0, 0.06f);
  const Rect r{c.x() - size.x() / 2, c.z() - size.z() / 2, c.x() + size.x() / 2,
               c.z() + size.z() / 2};
  if (!clear_at(r, y, y + oh, Mode::Mounted)) return;
  blocks_.push_back({r, y, y + oh, Mode::Mounted});
  window_ = {wall, s - ow / 2, s + ow / 2, y, y + oh};
  openings_.push_back({wall, s - ow / 2, s + ow / 2, y, y + oh});
  const float t = kRoomWallThickness;

  // The window: frame and glazing bars in the wall's thickness (a sill proud
  // of it), and the glass between them; model frame as an asset's (pivot at
  // the base centre on the wall's inner face, front +z into the room).
  Model model;
  model.source = "window_opening";
  std::vector<Material> materials(2);
  materials[0].name = "window_frame";
  materials[0].base_color = {0.93f, 0.93f, 0.91f, 1};
  materials[1].name = "window_glass";
  materials[1].base_color = {0.80f, 0.88f, 0.94f, 1};
  MeshPart frame;
  frame.material = 0;
  const auto box = [](MeshPart& part, const V& box_size, const V& centre) {
    MeshPart b = std::move(make_box_model(box_size, centre, part.material).parts[0]);
    const auto base = static_cast<std::uint32_t>(part.positions.size());
    part.positions.insert(part.positions.end(), b.positions.begin(), b.positions.end());
    part.normals.insert(part.normals.end(), b.normals.begin(), b.normals.end());
    for (const auto index : b.indices) part.indices.push_back(base + index);
  };
  constexpr float f = 0.05f, bar = 0.03f;
  box(frame, V(ow + 0.08f, 0.04f, t + 0.06f), V(0, 0.02f, 0.06f - (t + 0.06f) / 2));  // sill
  box(frame, V(ow, f, t), V(0, oh - f / 2, -t / 2));
  box(frame, V(f, oh - 0.04f, t), V(-ow / 2 + f / 2, 0.04f + (oh - 0.04f) / 2, -t / 2));
  box(frame, V(f, oh - 0.04f, t), V(ow / 2 - f / 2, 0.04f + (oh - 0.04f) / 2, -t / 2));
  box(frame, V(bar, oh - f - 0.04f, bar), V(0, 0.04f + (oh - f - 0.04f) / 2, -t / 2));
  box(frame, V(ow - 2 * f, bar, bar), V(0, 0.04f + 0.6f * (oh - f - 0.04f), -t / 2));
  model.parts.push_back(std::move(frame));
  std::vector<Texture> textures;
  if (config_.textures) {
    // Clear glass with a few opaque highlights: texels of alpha 0 are cut out
    // (the renderer draws no blending), so the backdrop shows through.
    constexpr int kSide = 32;
    Texture glass;
    glass.source = "datnav window glass";
    glass.width = glass.height = kSide;
    glass.rgba.assign(std::size_t(kSide) * kSide * 4, 0);
    for (int row = 0; row < kSide; ++row) {
      for (int col = 0; col < kSide; ++col) {
        const int diagonal = (row + col) % kSide;
        if (diagonal < 9 || diagonal > 12) continue;
        std::uint8_t* texel = &glass.rgba[(std::size_t(row) * kSide + col) * 4];
        texel[0] = 225, texel[1] = 238, texel[2] = 246, texel[3] = 255;
      }
    }
    textures.push_back(std::move(glass));
    materials[1].texture = 0;
    materials[1].base_color = {1, 1, 1, 1};
    MeshPart pane =
        std::move(make_box_model(V(ow - 2 * f, oh - f - 0.04f, 0.006f),
                                 V(0, 0.04f + (oh - f - 0.04f) / 2, -t / 2 - bar / 2 - 0.004f), 1)
                      .parts[0]);
    planar_uvs(pane, V::Zero(), std::max(ow, oh));
    model.parts.push_back(std::move(pane));
  }
  for (const auto& part : model.parts)
    for (const auto& q : part.positions) model.bounds.extend(q);
  const int m = add_model(scene_, std::move(model), std::move(materials), std::move(textures));
  int count = 0;
  for (const auto& o : scene_.objects) count += o.category == "Window";
  SceneObject o;
  o.id = "Window_" + std::to_string(count);
  o.category = "Window";
  o.model = m;
  o.transform =
      Eigen::Translation3f(wall_frame(wall, s, 0, y)) *
      Eigen::AngleAxisf(static_cast<float>(wall_yaw(wall)) * float(M_PI) / 180.0f, V::UnitY());
  scene_.objects.push_back(o);
  source_.push_back("datnav window opening (frame and glass)");
  license_.push_back("CC0-1.0");
  yaw_.push_back(wall_yaw(wall));

  // The backdrop: a back plane kBack beyond the wall and two side planes
  // joining it to the wall, facing the window, tall and wide enough that
  // every view out through the opening ends on them (a view that grazes the
  // wall runs sideways onto a side plane): bands of ground, a hedge and sky.
  // Vertical planes only, so that no floor lies outside.
  constexpr float kBack = 2.0f, kSide = 3.0f, kBottom = -5.0f;
  const float top = height_ + 6.0f, horizon = 1.1f, hedge = 1.9f;
  Model backdrop;
  backdrop.source = "window_backdrop";
  const float bands[4] = {kBottom, horizon, hedge, top};
  const Eigen::Vector3f colours[3] = {
      {0.45f, 0.55f, 0.36f}, {0.22f, 0.40f, 0.22f}, {0.66f, 0.80f, 0.93f}};
  const int first_material = static_cast<int>(scene_.materials.size());
  for (int band = 0; band < 3; ++band) {
    Material mat;
    mat.name = band == 0 ? "backdrop_ground" : band == 1 ? "backdrop_hedge" : "backdrop_sky";
    mat.base_color = {colours[band].x(), colours[band].y(), colours[band].z(), 1};
    scene_.materials.push_back(mat);
    MeshPart part;
    part.material = first_material + band;
    const float y0 = bands[band], y1 = bands[band + 1];
    // Quad corners as (along offset from s, outward distance beyond the
    // outer face), a back plane and the two sides, each facing the window.
    const float half = ow / 2 + kSide;
    const float quads[3][4] = {
        {-half, kBack, half, kBack}, {-half, 0, -half, kBack}, {half, kBack, half, 0}};
    for (const auto& q : quads) {
      const V a0 = wall_frame(wall, s + q[0], -(t + q[1]), y0) - wall_frame(wall, s, -t, 0);
      const V a1 = wall_frame(wall, s + q[2], -(t + q[3]), y0) - wall_frame(wall, s, -t, 0);
      const V up(0, y1 - y0, 0);
      V normal = (a1 - a0).cross(up).normalized();
      if (normal.dot(-a0) < 0) normal = -normal;  // walls 2 and 3 mirror (s, offset)
      const auto base = static_cast<std::uint32_t>(part.positions.size());
      for (const V& p : {a0, a1, V(a1 + up), V(a0 + up)}) {
        part.positions.push_back(p);
        part.normals.push_back(normal);
      }
      for (const std::uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) part.indices.push_back(base + i);
    }
    backdrop.parts.push_back(std::move(part));
  }
  for (const auto& part : backdrop.parts)
    for (const auto& q : part.positions) backdrop.bounds.extend(q);
  scene_.models.push_back(std::move(backdrop));
  ArchitecturePiece piece;
  piece.model = static_cast<int>(scene_.models.size()) - 1;
  piece.transform = Eigen::Translation3f(wall_frame(wall, s, -t, 0));
  scene_.architecture.push_back(piece);
}

// The four walls of a single room with its door's and window's openings cut
// through them: one model, like an apartment room's walls.
void Layout::open_walls() {
  const float t = kRoomWallThickness;
  MeshPart walls = detail::walls_with_openings(width_, depth_, height_, t, openings_, wall_mat_);
  if (const auto it = shell_metres_.find(wall_mat_); it != shell_metres_.end())
    planar_uvs(walls, V::Zero(), it->second);
  Model model;
  model.source = "shell_walls";
  model.parts.push_back(std::move(walls));
  for (const auto& q : model.parts[0].positions) model.bounds.extend(q);
  scene_.models.push_back(std::move(model));
  ArchitecturePiece a;
  a.model = static_cast<int>(scene_.models.size()) - 1;
  a.transform = Eigen::Translation3f(V::Zero());
  scene_.architecture.push_back(a);
}

// A room of an apartment: its size comes from the plan; while it is
// furnished it stands alone behind closed walls (the apartment's walls with
// their doorways replace them later), with the floor and wall in front of
// every doorway kept clear, the light switch beside the first doorway and a
// window on an outside wall.
void Layout::apartment_shell() {
  width_ = plan_->width;
  depth_ = plan_->depth;
  height_ = plan_->height;
  const Palette& floor = kFloors[rng_.below(std::size(kFloors))];
  const int floor_mat = shell_material("floor", floor.r, floor.g, floor.b);
  const Palette& wall = kWalls[rng_.below(std::size(kWalls))];
  const int wall_mat = shell_material("wall", wall.r, wall.g, wall.b);
  const int ceiling_mat = shell_material("ceiling", 0.95f, 0.95f, 0.93f);
  if (config_.textures) texture_shell(floor_mat, wall_mat);
  box_shell(floor_mat, wall_mat, ceiling_mat);
  assert(!plan_->openings.empty());
  for (const auto& o : plan_->openings) {
    constexpr float kMouth = 0.8f, kSide = 0.1f;
    Rect r;
    switch (o.wall) {
      case 0:
        r = {o.s0 - kSide, 0, o.s1 + kSide, kMouth};
        break;
      case 1:
        r = {width_ - kMouth, o.s0 - kSide, width_, o.s1 + kSide};
        break;
      case 2:
        r = {o.s0 - kSide, depth_ - kMouth, o.s1 + kSide, depth_};
        break;
      default:
        r = {0, o.s0 - kSide, kMouth, o.s1 + kSide};
        break;
    }
    blocks_.push_back({r, 0, height_, Mode::Opening});
  }
  const auto& main = plan_->openings.front();
  door_wall_ = main.wall;
  door_s_ = (main.s0 + main.s1) / 2;
  {
    float x, z;
    wall_point(door_wall_, door_s_, 0.5f, x, z);
    scene_.agent_start =
        Eigen::Vector2f(std::round(x / kGrid) * kGrid, std::round(z / kGrid) * kGrid);
  }
  const bool after = rng_.chance(0.5f);
  int sw = place_wall("LightSwitch", main.wall, after ? main.s1 + 0.2f : main.s0 - 0.2f, 1.15f,
                      Mode::Mounted);
  if (sw < 0)
    sw = place_wall("LightSwitch", main.wall, after ? main.s0 - 0.2f : main.s1 + 0.2f, 1.15f,
                    Mode::Mounted);
  need(sw, "the light switch");
  if (plan_->entrance_wall >= 0) {
    const float len = wall_length(plan_->entrance_wall);
    place_wall("Door", plan_->entrance_wall, len / 2, 0, Mode::Mounted);  // decoration only
  }
  std::vector<int> outside = plan_->exterior_walls;
  rng_.shuffle(outside);
  const float y = config_.type == RoomType::Bathroom && !plan_->hallway ? 1.4f : 0.95f;
  bool window = false;
  for (int w : outside) {
    const float wlen = wall_length(w);
    for (int t = 0; t < 6 && !window && wlen > 1.8f; ++t)
      window = place_wall("Window", w, rng_.range(0.9f, wlen - 0.9f), y, Mode::Mounted) >= 0;
  }
}

// A hallway keeps its floor free: pictures on the walls, perhaps a rug and a
// plant at a blind end.
void Layout::hallway() {
  for (int k = 0; k < 2; ++k) {
    if (rng_.chance(0.6f)) place_wall_random("Painting", 20, 1.4f, Mode::Mounted);
  }
  if (rng_.chance(0.5f)) place_free("Rug", 20, Mode::Flat);
  if (rng_.chance(0.5f)) place_wall_random("FloorPlant", 10);
}

int Layout::desk_corner(std::vector<int>& surfaces) {
  const int desk = place_wall_random("Desk", 40);
  need(desk, "a desk");
  surfaces.push_back(desk);
  // The chair in front of the desk, facing it.
  const SceneObject& d = scene_.objects[desk];
  const int yaw = yaw_[desk];
  const float a = static_cast<float>(yaw) * float(M_PI) / 180.0f;
  const V front(std::sin(a), 0, std::cos(a));
  const float depth = asset("Desk")->size().z();
  const float chair_d = asset("Chair")->size().z();
  const V c = d.transform.translation() + front * (depth / 2 + chair_d / 2 + 0.05f);
  int chair = place_at("Chair", c.x(), c.z(), (yaw + 180) % 360, 0, Mode::Floor);
  if (chair < 0) chair = place_wall_random("Chair", 30);
  need(chair, "a chair");
  return desk;
}

void Layout::kitchen() {
  // Counter run along one wall (and round a corner when it is short).
  std::vector<int> walls = {0, 1, 2, 3};
  rng_.shuffle(walls);
  std::stable_partition(walls.begin(), walls.end(), [&](int w) { return w != door_wall_; });
  const int a = walls[0];
  const int b = (a + (rng_.chance(0.5f) ? 1 : 3)) % 4;
  std::vector<std::string> modules = {"KitchenSink", "Counter", "Counter", "Counter",
                                      "Counter",     "Counter", "Counter", "Counter"};
  rng_.shuffle(modules);
  std::vector<int> counters;
  int sink = -1, fridge = -1;
  auto run = [&](int wall, bool with_fridge) {
    float s = 0.0f;
    const float len = wall_length(wall);
    std::size_t next = 0;
    bool fridge_pending = with_fridge;
    while (s < len && next < modules.size()) {
      const std::string kind = fridge_pending ? "Fridge" : modules[next];
      const float w = asset(kind)->size().x();
      if (s + w > len + 1e-3f) break;
      const int placed = place_wall(kind, wall, s + w / 2 + 0.005f, 0, Mode::Floor);
      if (placed < 0) {
        s += 0.1f;
        continue;
      }
      s += w + 0.01f;
      if (fridge_pending) {
        fridge = placed;
        fridge_pending = false;
        s += 0.02f;
        continue;
      }
      if (kind == "KitchenSink") sink = placed;
      if (kind == "Counter") counters.push_back(placed);
      ++next;
    }
    modules.erase(modules.begin(), modules.begin() + static_cast<long>(next));
  };
  run(a, true);
  if (!modules.empty()) run(b, false);
  if (fridge < 0) fridge = place_wall_random("Fridge");
  if (sink < 0) sink = place_wall_random("KitchenSink");
  need(fridge, "the fridge");
  need(sink, "the sink");
  // The cooktop on a counter wide enough for it.
  const float cooktop_w = asset("Cooktop")->size().x(), cooktop_d = asset("Cooktop")->size().z();
  int cooktop = -1;
  for (std::size_t k = 0; k < counters.size() && cooktop < 0; ++k) {
    const std::size_t idx = (k + counters.size() / 2) % counters.size();
    const int host = counters[idx];
    const V size = asset("Counter")->size();
    if (size.x() < cooktop_w + 0.01f || size.z() < cooktop_d + 0.01f) continue;
    if (!statics_) build_physics();
    const V p = scene_.objects[host].transform.translation();
    const auto hit = statics_->ray_cast(V(p.x(), 2.0f, p.z()), V(p.x(), 0.1f, p.z()));
    if (!hit || hit->object != host) continue;
    cooktop = add_object(*asset("Cooktop"), V(p.x(), hit->point.y() + 0.001f, p.z()), yaw_[host],
                         true, host);
    scene_.objects[cooktop].world_bounds.setEmpty();
    counters.erase(counters.begin() + static_cast<long>(idx));
  }
  need(cooktop, "the cooktop");
  statics_.reset();  // the cooktop is new static geometry
  scene_.compute_bounds();
  need(counters.size() >= 2 ? 0 : -1, "enough counters");

  // Table with chairs, else chairs along a wall.
  int table = place_free("DiningTable", 40);
  std::vector<int> tops = counters;
  int chairs = 0;
  if (table >= 0) {
    tops.push_back(table);
    scene_.compute_bounds();
    const Eigen::AlignedBox3f& tb = scene_.objects[table].world_bounds;
    const float cd = asset("Chair")->size().z();
    const V c = tb.center();
    const float spots[4][3] = {{c.x(), tb.min().z() - cd / 2 - 0.06f, 0},
                               {c.x(), tb.max().z() + cd / 2 + 0.06f, 180},
                               {tb.min().x() - cd / 2 - 0.06f, c.z(), 90},
                               {tb.max().x() + cd / 2 + 0.06f, c.z(), 270}};
    for (const auto& spot : spots) {
      if (place_at("Chair", spot[0], spot[1], static_cast<int>(spot[2]), 0, Mode::Floor) >= 0)
        ++chairs;
    }
  }
  if (chairs == 0) need(place_wall_random("Chair"), "a chair");
  if (rng_.chance(0.4f)) place_wall_random("Stool", 10);
  need(place_wall_random("GarbageCan", 60), "the garbage can");

  scene_.compute_bounds();
  build_physics();
  std::vector<int> on_cooktop = {cooktop};
  for (int c : counters) on_cooktop.push_back(c);
  need(place_on("Microwave", counters), "the microwave");
  need(place_on("CoffeeMachine", counters), "the coffee machine");
  need(place_on("Toaster", counters), "the toaster");
  need(place_on("Kettle", counters), "the kettle");
  need(place_on("Pot", on_cooktop), "the pot");
  need(place_on("Pan", on_cooktop), "the pan");
  need(place_on("Plate", tops), "a plate");
  need(place_on("Bowl", tops), "a bowl");
  need(place_on("CellPhone", tops), "the cell phone");
  if (table >= 0 && rng_.chance(0.6f)) place_on("Plate", {table}, false, 10);
  for (const char* kind : {"Mug", "Bottle", "SmallPlant", "Mug"}) {
    if (rng_.chance(0.6f)) place_on(kind, tops, false, 10);
  }
  surfaces_ = tops;
  counters_ = counters;
}

void Layout::living_room() {
  const int sofa_wall = rng_.below(4);
  const float len = wall_length(sofa_wall);
  int sofa = -1;
  for (int t = 0; t < 20 && sofa < 0; ++t) {
    sofa = place_wall("Sofa", sofa_wall, rng_.range(len * 0.3f, len * 0.7f));
  }
  if (sofa < 0) sofa = place_wall_random("Sofa", 40);
  need(sofa, "the sofa");
  const int wall = [&] {
    const int yaw = yaw_[sofa];
    return yaw == 0 ? 0 : yaw == 270 ? 1 : yaw == 180 ? 2 : 3;
  }();
  const int opposite = (wall + 2) % 4;
  const V sp = scene_.objects[sofa].transform.translation();
  const float s = wall % 2 == 0 ? sp.x() : sp.z();
  int stand = -1;
  for (int t = 0; t < 10 && stand < 0; ++t)
    stand = place_wall("TVStand", opposite, s + rng_.range(-0.5f, 0.5f));
  if (stand < 0) stand = place_wall_random("TVStand", 40);
  need(stand, "the TV stand");
  // Coffee table in front of the sofa.
  const float a = static_cast<float>(yaw_[sofa]) * float(M_PI) / 180.0f;
  const V front(std::sin(a), 0, std::cos(a));
  const V ct =
      sp + front * (asset("Sofa")->size().z() / 2 + 0.45f + asset("CoffeeTable")->size().z() / 2);
  int table = place_at("CoffeeTable", ct.x(), ct.z(), yaw_[sofa], 0, Mode::Floor);
  if (table < 0) table = place_free("CoffeeTable");
  need(table, "the coffee table");
  std::vector<int> surfaces = {table};
  desk_corner(surfaces);
  need(place_wall_random("FloorLamp", 60), "the floor lamp");
  const int shelf = place_wall_random("Shelf", 30);
  need(place_wall_random("GarbageCan", 60), "the garbage can");
  if (rng_.chance(0.7f)) place_wall_random("ArmChair", 20);
  if (rng_.chance(0.7f)) place_wall_random("FloorPlant", 20);
  if (rng_.chance(0.6f)) place_free("Rug", 20, Mode::Flat);
  if (rng_.chance(0.7f)) place_wall_random("Painting", 20, 1.4f, Mode::Mounted);

  scene_.compute_bounds();
  build_physics();
  need(place_on("Television", {stand}, true), "the television");
  need(place_on("Laptop", {surfaces[1]}), "the laptop");
  need(place_on("DeskLamp", {surfaces[1]}), "the desk lamp");
  need(place_on("RemoteControl", {table, sofa}), "the remote control");
  need(place_on("Book", {table}), "a book");
  std::vector<int> book_places = surfaces;
  if (shelf >= 0) book_places.push_back(shelf);
  place_on("Book", book_places, false, 10);
  need(place_on("CellPhone", surfaces), "the cell phone");
  for (const char* kind : {"Mug", "SmallPlant", "Bottle"}) {
    if (rng_.chance(0.5f)) place_on(kind, surfaces, false, 10);
  }
  surfaces_ = book_places;
}

void Layout::bedroom() {
  int bed = -1;
  for (int t = 0; t < 30 && bed < 0; ++t) {
    const int wall = rng_.below(4);
    const float len = wall_length(wall);
    bed = place_wall("Bed", wall, rng_.range(len * 0.3f, len * 0.7f));
  }
  need(bed, "the bed");
  const int wall = [&] {
    const int yaw = yaw_[bed];
    return yaw == 0 ? 0 : yaw == 270 ? 1 : yaw == 180 ? 2 : 3;
  }();
  const V bp = scene_.objects[bed].transform.translation();
  const float s = wall % 2 == 0 ? bp.x() : bp.z();
  const float half = asset("Bed")->size().x() / 2 + asset("NightStand")->size().x() / 2 + 0.05f;
  std::vector<int> stands;
  for (float side : {-1.0f, 1.0f}) {
    const int n = place_wall("NightStand", wall, s + side * half);
    if (n >= 0) stands.push_back(n);
  }
  if (stands.empty()) {
    const int n = place_wall_random("NightStand", 40);
    if (n >= 0) stands.push_back(n);
  }
  need(stands.empty() ? -1 : 0, "a night stand");
  std::vector<int> surfaces = stands;
  desk_corner(surfaces);
  need(place_wall_random("GarbageCan", 60), "the garbage can");
  if (rng_.chance(0.7f)) place_wall_random("Dresser", 20);
  if (rng_.chance(0.4f)) place_wall_random("Shelf", 20);
  if (rng_.chance(0.5f)) place_free("Rug", 20, Mode::Flat);
  if (rng_.chance(0.6f)) place_wall_random("Painting", 20, 1.4f, Mode::Mounted);

  scene_.compute_bounds();
  build_physics();
  const int desk = surfaces[stands.size()];
  need(place_on("AlarmClock", stands), "the alarm clock");
  need(place_on("Laptop", {desk}), "the laptop");
  need(place_on("DeskLamp", {desk}), "the desk lamp");
  if (rng_.chance(0.5f)) place_on("DeskLamp", stands, false, 10);
  need(place_on("Book", surfaces), "a book");
  need(place_on("CellPhone", surfaces), "the cell phone");
  for (const char* kind : {"Mug", "Bottle", "Book"}) {
    if (rng_.chance(0.5f)) place_on(kind, surfaces, false, 10);
  }
  surfaces_ = surfaces;
}

void Layout::bathroom() {
  // Bath (or shower) in a corner first: it is the largest piece.
  const std::string wet = rng_.chance(0.6f) ? "Bathtub" : "ShowerStall";
  int tub = -1;
  for (int t = 0; t < 30 && tub < 0; ++t) {
    const int wall = rng_.below(4);
    const float w = asset(wet)->size().x(), len = wall_length(wall);
    if (w > len) continue;
    tub = place_wall(wet, wall, rng_.chance(0.5f) ? w / 2 + 0.005f : len - w / 2 - 0.005f);
  }
  if (tub < 0) tub = place_wall_random(wet == "Bathtub" ? "ShowerStall" : "Bathtub", 30);
  need(tub, "the bath or shower");
  const int toilet = place_wall_random("Toilet", 60);
  need(toilet, "the toilet");
  const int sink = place_wall_random("BathroomSink", 60);
  need(sink, "the sink");
  // Mirror above the sink, toilet paper beside the toilet.
  {
    const V p = scene_.objects[sink].transform.translation();
    const int yaw = yaw_[sink];
    const int wall = yaw == 0 ? 0 : yaw == 270 ? 1 : yaw == 180 ? 2 : 3;
    place_wall("Mirror", wall, wall % 2 == 0 ? p.x() : p.z(), 1.25f, Mode::Mounted);
    const V q = scene_.objects[toilet].transform.translation();
    const int twall = yaw_[toilet] == 0 ? 0 : yaw_[toilet] == 270 ? 1 : yaw_[toilet] == 180 ? 2 : 3;
    const float ts = twall % 2 == 0 ? q.x() : q.z();
    if (place_wall("ToiletPaper", twall, ts + 0.4f, 0.65f, Mode::Mounted) < 0)
      place_wall("ToiletPaper", twall, ts - 0.4f, 0.65f, Mode::Mounted);
  }
  need(place_wall_random("GarbageCan", 80), "the garbage can");
  if (rng_.chance(0.8f)) place_wall_random("TowelRack", 20, 1.0f, Mode::Mounted);
  if (rng_.chance(0.3f)) place_free("Rug", 10, Mode::Flat);
  surfaces_ = {sink, toilet};
}

// The RoboTHOR targets of an apartment's room that its single-room layout
// does not always hold (robothor_targets_of), placed after that layout so
// that its draws stay as they were: small ones on the surfaces the layout
// used (dropped and settled with the rest), balls and bats on the floor by a
// wall. Every placement here is static floor furniture or a small object on a
// receptacle present when the statics were built, so the statics' object
// indices stay those of the scene.
void Layout::robothor_objects() {
  const bool primary = plan_->primary;
  const auto count = [&](std::string_view category) {
    int n = 0;
    for (const auto& o : scene_.objects) n += o.category == category;
    return n;
  };
  // `place` unless the room already holds `category`; in a primary room it
  // must succeed, elsewhere it is tried with probability `chance`.
  const auto add = [&](std::string_view category, float chance, const auto& place) {
    if (count(category) == 0 && (primary || rng_.chance(chance))) {
      const int object = place();
      if (primary) need(object, "a " + std::string(category));
    }
    if (primary) required_.emplace_back(category);
  };
  switch (config_.type) {
    case RoomType::Kitchen:
      add("Apple", 0.5f, [&] { return place_on("Apple", surfaces_); });
      add("Mug", 0.5f, [&] { return place_on("Mug", surfaces_); });
      add("SprayBottle", 0.5f, [&] { return place_on("SprayBottle", counters_); });
      if (rng_.chance(0.4f)) place_on("Apple", surfaces_, false, 10);
      break;
    case RoomType::LivingRoom:
      add("HousePlant", 0.5f, [&] {
        const int plant = place_wall_random("FloorPlant", 40);
        return plant >= 0 ? plant : place_on("SmallPlant", surfaces_);
      });
      add("Vase", 0.5f, [&] { return place_on("Vase", surfaces_); });
      break;
    case RoomType::Bedroom:
      add("BasketBall", 0.5f, [&] { return place_wall_random("BasketBall", 60); });
      add("BaseballBat", 0.5f, [&] { return place_wall_random("BaseballBat", 60); });
      break;
    case RoomType::Bathroom:
      if (rng_.chance(0.6f)) place_on("SprayBottle", surfaces_, false, 20);
      break;
  }
}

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
