// Loading scenes: a scene folder / scene.json, or a bare mesh file.
//
// scene.json (format "datnav-scene/1"), every field documented in sim/README.md:
//   name, room_type, up_axis ("y"|"z"), unit_scale, architecture[{mesh, transform}],
//   objects[{id, category, mesh, transform, static, parent}], agent_start [x, z].
#pragma once

#include <string>
#include <string_view>

#include "datnav/assets/mesh_import.h"
#include "datnav/assets/scene.h"
#include "datnav/base/expected.h"

namespace datnav {

struct SceneLoadOptions {
  // For bare mesh files only (scene.json declares its own): up axis and scale.
  UpAxis up = UpAxis::Y;
  float unit_scale = 1.0f;
  // Bare mesh files only: nodes whose names carry a category name
  // (category_from_node_name) become static scene objects, each holding the
  // meshes of its node and the node's children; everything else stays
  // architecture. Refused for scene folders and scene.json files.
  bool objects_from_nodes = false;
  // ImportOptions::decode_textures for every mesh of the scene.
  bool decode_textures = true;
};

// The category a mesh node's name carries, or "" when it names none: matched
// case-insensitively against categories.h after splitting the name into words
// at anything but letters and digits and dropping numbers at the ends of
// words ("Chair", "chair_2", "Fridge.001", "coffee table" -> CoffeeTable),
// the longest run of leading words first. A leading IFC product type is
// passed over for the name after it ("IfcFurnishingElement_Sofa_2O2Fr...",
// "IfcFurnishingElement/Sofa" -> Sofa) and else stands for itself ("IfcDoor"
// -> Door). The building shell's categories (Floor, Wall, Ceiling, Structure)
// are not matched: those nodes stay architecture.
std::string category_from_node_name(std::string_view name);

// `path` is a folder holding scene.json, a scene.json file, or any mesh file
// assimp reads (the whole mesh becomes static architecture with no objects,
// unless options.objects_from_nodes).
Expected<Scene> load_scene(const std::string& path, const SceneLoadOptions& options = {});

// Parses scene.json text; mesh paths are resolved against `base_dir`.
Expected<Scene> parse_scene_json(const std::string& json_text, const std::string& file_name,
                                 const std::string& base_dir, bool decode_textures = true);

// True when `path` names a scene folder or a .json file rather than a mesh.
bool is_scene_description(const std::string& path);

}  // namespace datnav
