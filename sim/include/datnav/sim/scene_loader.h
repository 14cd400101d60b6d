// Loading scenes: a scene folder / scene.json, or a bare mesh file.
//
// scene.json (format "datnav-scene/1"), every field documented in sim/README.md:
//   name, room_type, up_axis ("y"|"z"), unit_scale, architecture[{mesh, transform}],
//   objects[{id, category, mesh, transform, static, parent}], agent_start [x, z].
#pragma once

#include <string>

#include "datnav/sim/expected.h"
#include "datnav/sim/mesh_import.h"
#include "datnav/sim/scene.h"

namespace datnav {

struct SceneLoadOptions {
  // For bare mesh files only (scene.json declares its own): up axis and scale.
  UpAxis up = UpAxis::Y;
  float unit_scale = 1.0f;
};

// `path` is a folder holding scene.json, a scene.json file, or any mesh file
// assimp reads (the whole mesh becomes static architecture with no objects).
Expected<Scene> load_scene(const std::string& path, const SceneLoadOptions& options = {});

// Parses scene.json text; mesh paths are resolved against `base_dir`.
Expected<Scene> parse_scene_json(const std::string& json_text, const std::string& file_name,
                                 const std::string& base_dir);

// True when `path` names a scene folder or a .json file rather than a mesh.
bool is_scene_description(const std::string& path);

}  // namespace datnav
