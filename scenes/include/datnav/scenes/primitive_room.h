// Rooms built from primitive boxes, written as a scene folder (scene.json plus
// GLB meshes exported through assimp). The built-in default scene of the
// README's main job and of the benchmarks; the full procedural library of real
// furniture models grows from here.
#pragma once

#include <string>
#include <vector>

#include "datnav/assets/scene.h"
#include "datnav/base/expected.h"

namespace datnav::scenes {

struct PrimitiveRoomConfig {
  float width = 6.0f;           // interior size along x, m
  float depth = 6.0f;           // interior size along z, m
  float wall_height = 2.5f;     // m
  float wall_thickness = 0.1f;  // m
  bool ceiling = true;
  bool furnished = true;  // a living-room-like set of boxes with target objects
};

// The room as an in-memory scene (interior x in [0, width], z in [0, depth]).
Scene make_primitive_room(const PrimitiveRoomConfig& config = {});

// Writes `scene` as a scene folder: one GLB per model plus scene.json.
// Fails with a message naming the file that could not be written.
Expected<std::string> write_scene_folder(const Scene& scene, const std::string& folder);

// What scene.json may carry beyond the geometry (the loader ignores or accepts
// these): per-object model source and licence, and free-form JSON text for
// the "metadata" and "attribution" fields ("" = none).
struct SceneFolderExtras {
  std::vector<std::string> object_source;   // empty or one per scene object
  std::vector<std::string> object_license;  // empty or one per scene object
  std::string metadata_json;
  std::string attribution_json;
};
Expected<std::string> write_scene_folder(const Scene& scene, const std::string& folder,
                                         const SceneFolderExtras& extras);

}  // namespace datnav::scenes
