// Internal to datnav_scenes: the room generator's layout and furnishing code,
// shared by single rooms (room_generator.cpp) and the rooms of an apartment
// (apartment_generator.cpp).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "datnav/base/expected.h"
#include "datnav/nav/world.h"
#include "datnav/scenes/asset_pack.h"
#include "datnav/scenes/primitive_room.h"
#include "datnav/scenes/room_generator.h"

namespace datnav::scenes::detail {

// An opening in one wall of a room, in the room's frame: wall w (0: z = 0,
// 1: x = width, 2: z = depth, 3: x = 0) open from s0 to s1 along it and from
// y0 to y1 above the floor (a doorway: 0 to 2.1 m; a window: sill to top), m.
struct WallOpening {
  int wall = 0;
  float s0 = 0, s1 = 0;
  float y0 = 0, y1 = 2.1f;
};

// The four walls around a room's interior (x in [0, width], z in [0, depth],
// `height` high, `thickness` thick outside it; walls 0 and 2 run over the
// corners) with `openings` cut through them, as one part of boxes in
// `material` (no uvs): the shell of apartments' rooms and of single rooms
// with a door or window opening.
MeshPart walls_with_openings(float width, float depth, float height, float thickness,
                             const std::vector<WallOpening>& openings, int material);

// What an apartment fixes for one of its rooms before it is furnished.
struct RoomPlan {
  bool hallway = false;                    // no furniture, no targets of its own
  float width = 0, depth = 0, height = 0;  // interior, m (multiples of the grid)
  std::vector<WallOpening> openings;       // first one: the room's main doorway
  std::vector<int> exterior_walls;         // walls that may carry a window
  int entrance_wall = -1;                  // wall with the flat's front door, or -1
  // The apartment's first room of its type: it must hold the RoboTHOR targets
  // (categories.h, robothor set) that apartments keep in rooms of that type
  // besides those its layout always has: kitchen Apple, Mug, SprayBottle;
  // living room HousePlant, Vase; bedroom BaseballBat, BasketBall. With
  // AlarmClock, Bowl, GarbageCan, Laptop, RemoteControl and Television from
  // the single-room layouts, an apartment holds all 13. Later rooms of the
  // type get each of them with probability 0.5; bathrooms a SprayBottle with
  // probability 0.6.
  bool primary = false;
  std::uint64_t look_key = 0;  // random stream of the floor and wall textures
};

struct FurnishedRoom {
  GeneratedRoom room;                      // in the room's own frame, closed walls
  std::vector<const Asset*> model_assets;  // per room.scene model; nullptr for the shell
  // Floor, wall, ceiling (room.scene's materials 0-2): metres one copy of the
  // material's texture covers, 0 when plain.
  float shell_metres[3] = {0, 0, 0};
};

// Lays out and furnishes one room of an apartment with the single rooms'
// layouts (`config.type` picks kitchen, living room, bedroom or bathroom;
// ignored for a hallway), settles it and checks it behind closed walls,
// trying attempts 0..config.max_attempts-1 of the random stream keyed by
// `key`. Fails when no attempt passes or an asset cannot be read.
Expected<FurnishedRoom> furnish_room(AssetPack& pack, const GenerateConfig& config,
                                     const RoomPlan& plan, std::uint64_t key);

// How `target` is seen in `world`, whose scene is `scene`: its instances and
// the reachable states from which one is visible. An Error says why it fails
// the room check (no instance, or none visible from any reachable state).
Expected<TargetVisibility> target_visibility(const World& world, const Scene& scene,
                                             std::string_view target);

// "" when the dynamic objects of `scene`, written as a scene folder and loaded
// back, stay within 1 cm for 1 s of simulation; else what moved.
std::string rest_problem(const Scene& scene);

// Writes `scene` as the folder `parent/<scene.name>`: first into a temporary
// sibling, renamed over the final folder only when complete.
Expected<std::string> write_scene_atomically(const Scene& scene, const std::string& parent,
                                             const SceneFolderExtras& extras);

}  // namespace datnav::scenes::detail
