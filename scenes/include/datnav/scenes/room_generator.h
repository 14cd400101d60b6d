// The procedural scene library: 4 room types x 30 floorplans.
//
// A room is a pure function of (seed, room type, floorplan, asset pack): a
// counter-based RNG keyed by those drives the shell (size, height, colours,
// door, window, light switch), the furniture layout by room type (counters,
// fridge, table and chairs in kitchens; sofa, TV, coffee table, desk, lamps
// and shelves in living rooms; bed, night stand and desk in bedrooms; toilet,
// sink and bath or shower in bathrooms) and the small objects dropped onto
// their receptacles and settled by a Bullet simulation. An attempt is kept
// only when every target of the room type is present and visible from a
// reachable state and all free floor is connected; otherwise the next attempt
// (a new RNG stream) is tried.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "datnav/assets/scene.h"
#include "datnav/base/categories.h"
#include "datnav/base/expected.h"
#include "datnav/scenes/asset_pack.h"

namespace datnav::scenes {

inline constexpr int kFloorplansPerType = 30;

// How a single room's door and window are built (GenerateConfig::doors,
// ::windows; rooms of an apartment keep their doorways and window panels).
enum class DoorStyle {
  // A kRoomDoorWidth x kRoomDoorHeight opening through the wall, centred on a
  // grid line, onto a corridor stub kRoomDoorStubDepth deep beyond the wall
  // (floor, two side walls, ceiling, an end wall) closed by the door panel
  // (the "Door" object) at its far end. The stub's floor is floor like any
  // other: the agent can walk into it, the grid and the success rule treat it
  // as part of the room, and every free cell of it must be reachable.
  Opening,
  Panel,  // a door panel on the closed wall (the library before openings)
};
enum class WindowStyle {
  // An opening through the wall the size of the pack's window (sill 0.95 m,
  // 1.4 m in bathrooms), framed by the "Window" object (frame, glazing bars
  // and, in textured rooms, a glass pane: clear with a few opaque highlights,
  // since the renderer draws no blending, solid for physics), with an
  // outdoor backdrop (sky, a hedge, ground) 2 m beyond the wall. Not
  // passable: the wall below the sill stops the capsule, and there is no
  // floor outside.
  Opening,
  Panel,  // a window panel on the closed wall (the library before openings)
};
inline constexpr float kRoomDoorWidth = 0.9f;       // opening of a DoorStyle::Opening door, m
inline constexpr float kRoomDoorHeight = 2.1f;      // m
inline constexpr float kRoomDoorStubDepth = 1.25f;  // corridor beyond the wall's outer face, m
inline constexpr float kRoomDoorStubWidth = 1.2f;   // corridor interior (wider doors: +0.1 m)
inline constexpr float kRoomWallThickness = 0.1f;   // single rooms' walls, m

// "train" (1-20), "val" (21, 23, ..., 29) or "test" (22, 24, ..., 30).
std::string_view floorplan_split(int floorplan);
// Folder name of a room, e.g. "kitchen_07".
std::string room_folder_name(RoomType type, int floorplan);

struct GenerateConfig {
  RoomType type = RoomType::Kitchen;
  int floorplan = 1;  // 1..30
  std::uint64_t seed = 0;
  int max_attempts = 40;
  // Textured rooms: furniture keeps its models' textures and the floor and
  // walls get procedural ones (shell_textures.h). Off: every texture is folded
  // into its mean colour and the shell is plain colours (the look of the
  // library before textures).
  bool textures = true;
  // Openings onto a corridor stub and onto an outdoor backdrop (the default),
  // or the panels of the library before them (byte for byte the same rooms).
  DoorStyle doors = DoorStyle::Opening;
  WindowStyle windows = WindowStyle::Opening;
};

// An opening through one of a room's walls, room frame: wall w (0: z = 0,
// 1: x = width, 2: z = depth, 3: x = 0), from s0 to s1 along it and from y0
// to y1 above the floor, m. wall -1: none.
struct RoomOpening {
  int wall = -1;
  float s0 = 0, s1 = 0, y0 = 0, y1 = 0;
};

struct TargetVisibility {
  std::string category;
  int instances = 0;
  int states_seeing = 0;  // reachable states from which an instance is visible
};

struct GeneratedRoom {
  Scene scene;
  std::vector<std::string> object_source;   // per scene object: model attribution
  std::vector<std::string> object_license;  // per scene object
  std::string pack;                         // "builtin" or "sh3d"
  std::string split;
  int floorplan = 0;
  std::uint64_t seed = 0;
  int attempt = 0;                         // 0-based attempt that passed the checks
  float width = 0, depth = 0, height = 0;  // interior, m
  std::string floor_style, wall_style;     // shell_style_name(), or "" for plain colours
  int positions = 0;                       // reachable grid positions
  std::vector<TargetVisibility> targets;   // every target of the room type
  int settle_steps = 0;                    // simulated physics steps
  float max_settle_displacement = 0;       // m, largest move of a dropped object
  // The door's and the window's openings (wall -1 where the room has a panel
  // instead, or no window).
  RoomOpening door, window;
};

// Fails with a message naming the room when the config is out of range or no
// attempt passes the checks, or when an asset cannot be read.
Expected<GeneratedRoom> generate_room(AssetPack& pack, const GenerateConfig& config);

// Writes the room as a scene folder `parent/<room_folder_name>`: first into a
// temporary sibling folder, which is renamed over the final one only when
// complete. Returns the final folder.
Expected<std::string> write_room(const GeneratedRoom& room, const std::string& parent);

}  // namespace datnav::scenes
