// Scene sets and episode datasets (gzip JSON close to Habitat's ObjectNav
// schema: episode_id, scene_id, start_position, start_rotation,
// object_category, info.geodesic_distance / info.optimal_actions), plus
// datnav's exact grid start pose.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "datnav/base/expected.h"
#include "datnav/base/protocol.h"
#include "datnav/nav/motion.h"

namespace datnav {

struct SceneEntry {
  std::string scene_id;   // folder name
  std::string path;       // folder holding scene.json
  std::string room_type;  // "kitchen", ..., "apartment"
  std::string split;      // "train", "val", "test" (scene.json metadata, else the floorplan number)
  int floorplan = 0;      // 1..30 (apartments 1..89), 0 when unknown
  // metadata.reachable_positions of a generated scene (grid cells the agent
  // can stand on), 0 when scene.json does not say: how much work a scene is.
  int reachable_positions = 0;
};

// Split of a floorplan number per docs/design.md: train 1-20, val odd 21-29, test even 22-30.
std::string split_of_floorplan(int floorplan);

// Every sub-folder of `dir` with a scene.json, sorted by name. Fails when the
// folder is missing or holds no scene, or a scene.json cannot be read.
Expected<std::vector<SceneEntry>> discover_scenes(const std::string& dir);

struct Episode {
  std::string episode_id;
  std::string scene_id;
  std::string room_type;
  std::string object_category;  // one of the 22 targets
  AgentPose start;              // grid pose (floor_y filled in when loaded against a world)
  float start_x = 0, start_y = 0, start_z = 0;  // m (Habitat's start_position)
  int optimal_actions = 0;                      // L*, Done included
  double geodesic_distance = 0;                 // m, along that shortest path
};

struct EpisodeGenConfig {
  std::string split = "test";
  int per_type = 250;
  std::uint64_t seed = 0;
  ProtocolConfig protocol;
};

// Start states uniform over reachable states (all rotations and horizons), a
// target present and visible from some reachable state, L* >= 2. Deterministic
// in the seed. per_type episodes for each room type with scenes in the split:
// the 4 single-room types in their order, then apartments (targets:
// targets_of_room_type), ids "<split>_<type>_<k>".
Expected<std::vector<Episode>> generate_episodes(const std::vector<SceneEntry>& scenes,
                                                 const EpisodeGenConfig& config);

Expected<std::string> write_episodes(const std::vector<Episode>& episodes, const std::string& file,
                                     const EpisodeGenConfig& config);
// Reads and validates the structure: malformed JSON, a missing field, an
// unknown category or duplicate episode_id -> a message naming the file and
// the episode. validate_against() checks scenes and start states.
Expected<std::vector<Episode>> read_episodes(const std::string& file);

// Every episode's scene exists in `scenes` and its start is a reachable state
// there (loads each scene once). Fills Episode::start.floor_y.
Expected<bool> validate_against(std::vector<Episode>& episodes,
                                const std::vector<SceneEntry>& scenes,
                                const ProtocolConfig& protocol, const std::string& file);

// Reads a whole (optionally gzip-compressed) file; fails naming it.
Expected<std::string> read_maybe_gzip(const std::string& file);

}  // namespace datnav
