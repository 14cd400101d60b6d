// The immutable scene model: geometry, materials and objects of one room.
//
// A Scene is produced by load_scene() (scene_loader.h) or built in code, and is
// never modified afterwards: the agent's pose and the physics state live in
// separate mutable objects (motion.h, physics.h). World frame: metres, y-up,
// right-handed, floor at y = 0 for generated scenes.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "datnav/base/categories.h"

namespace datnav {

// Decoded texture image, 8-bit RGBA, rows top to bottom.
struct Texture {
  std::string source;  // file path, "archive!/inner/path" or "<embedded N> in file"
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4 bytes
};

struct Material {
  std::string name;
  Eigen::Vector4f base_color{0.8f, 0.8f, 0.8f, 1.0f};  // linear RGBA in [0, 1]
  int texture = -1;  // index into Scene::textures, or -1 when untextured
};

// One triangle mesh with a single material, in its model's frame (metres, y-up).
struct MeshPart {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;  // unit length, same count as positions
  std::vector<Eigen::Vector2f> uvs;      // empty or same count as positions
  std::vector<std::uint32_t> indices;    // 3 per triangle
  int material = -1;                     // index into Scene::materials
  std::size_t triangle_count() const { return indices.size() / 3; }
};

// Geometry of one mesh file after import: node transforms, up axis and unit
// scale already applied.
struct Model {
  std::string source;  // path the model was read from
  std::vector<MeshPart> parts;
  Eigen::AlignedBox3f bounds;  // in the model frame, metres
  // The target set episodes in this scene ask for (see target_set).
  const TargetSet& targets() const;
  std::size_t triangle_count() const;
};

// A static piece of the room shell (floor, walls, ceiling, ...).
struct ArchitecturePiece {
  int model = -1;                                           // index into Scene::models
  Eigen::Affine3f transform = Eigen::Affine3f::Identity();  // model -> world
};

struct SceneObject {
  std::string id;        // unique within the scene, e.g. "Toaster_0"
  std::string category;  // one of categories.h
  int model = -1;        // index into Scene::models
  Eigen::Affine3f transform = Eigen::Affine3f::Identity();  // model -> world
  bool is_static = true;  // false: a small object with a convex body that physics may move
  int parent = -1;        // receptacle: index into Scene::objects, or -1
  Eigen::AlignedBox3f world_bounds;  // of the transformed mesh, metres
};

struct Scene {
  std::string name;
  std::string source;                    // scene.json or mesh file it came from
  std::optional<std::string> room_type;  // "kitchen", ... (absent for bare meshes)
  // Name of the scene's target set (categories.h): scene.json's "target_set";
  // empty: the room type's default (robothor for apartments, else ai2thor).
  std::string target_set;
  std::vector<Texture> textures;
  std::vector<Material> materials;
  std::vector<Model> models;
  std::vector<ArchitecturePiece> architecture;
  std::vector<SceneObject> objects;
  // Optional floor point (x, z) from which the navigable region is flood-filled.
  std::optional<Eigen::Vector2f> agent_start;
  Eigen::AlignedBox3f bounds;  // of everything, world frame
  // Loaded from a bare mesh file: make_world() moves it so its floor is y = 0.
  bool from_bare_mesh = false;

  // The target set episodes in this scene ask for (see target_set).
  const TargetSet& targets() const;
  std::size_t triangle_count() const;  // architecture + objects, as placed
  // Index of the object with this id, or -1.
  int find_object(const std::string& id) const;
  // Recompute SceneObject::world_bounds and Scene::bounds from the geometry.
  void compute_bounds();
};

// Adds a model to a scene, merging its materials/textures; returns its index.
int add_model(Scene& scene, Model model, std::vector<Material> materials,
              std::vector<Texture> textures);

// Axis-aligned box mesh of the given size (metres) centred at `centre`, for
// scenes built in code; outward normals, one material.
Model make_box_model(const Eigen::Vector3f& size, const Eigen::Vector3f& centre, int material,
                     const std::string& source = "<box>");

}  // namespace datnav
