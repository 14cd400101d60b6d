// Internal to datnav_scenes: the Layout of one generated room (shell and
// openings: room_shell.cpp; placement primitives: room_placement.cpp; the
// furnishing scripts of the four room types: room_scripts.cpp; settling,
// checks and the whole run: room_generator.cpp) and the small types it uses.
#pragma once

#include "datnav/base/random.h"
#include "datnav/scenes/room_generator.h"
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

namespace datnav::scenes::room_layout {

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
  // Materials of the floor, walls and ceiling (palettes drawn in that order),
  // the floor and wall textured when config_.textures.
  struct ShellMaterials {
    int floor, wall, ceiling;
  };
  ShellMaterials shell_materials();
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
  void window_backdrop(int wall, float s, float ow);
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

}  // namespace datnav::scenes::room_layout
