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

#include "datnav/scenes/asset_pack.h"
#include "datnav/sim/categories.h"
#include "datnav/sim/expected.h"
#include "datnav/sim/scene.h"

namespace datnav::scenes {

inline constexpr int kFloorplansPerType = 30;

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
};

// Fails with a message naming the room when the config is out of range or no
// attempt passes the checks, or when an asset cannot be read.
Expected<GeneratedRoom> generate_room(AssetPack& pack, const GenerateConfig& config);

// Writes the room as a scene folder `parent/<room_folder_name>`: first into a
// temporary sibling folder, which is renamed over the final one only when
// complete. Returns the final folder.
Expected<std::string> write_room(const GeneratedRoom& room, const std::string& parent);

}  // namespace datnav::scenes
