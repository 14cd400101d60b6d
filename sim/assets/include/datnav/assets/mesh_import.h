// Mesh import through assimp (GLB/glTF, OBJ+MTL, PLY, FBX, DAE, ...).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "datnav/assets/scene.h"
#include "datnav/base/expected.h"

namespace datnav {

enum class UpAxis { Y, Z };

struct ImportOptions {
  UpAxis up = UpAxis::Y;    // z-up files are rotated so that their +z becomes +y
  float unit_scale = 1.0f;  // metres per file unit (0.01 for centimetres)
  // Move the model so that its bounding box sits on y = 0 and is centred in x, z
  // (Sweet Home 3D models have arbitrary origins).
  bool pivot_at_base = false;
  // Extra rotation applied after the up axis (Sweet Home 3D's modelRotation).
  Eigen::Matrix3f model_rotation = Eigen::Matrix3f::Identity();
  // When set, the model is scaled along each axis so that its bounding box has
  // exactly this size (x, y, z in m), as Sweet Home 3D resizes every model to
  // its catalogue's width, height and depth. Applied after unit_scale.
  std::optional<Eigen::Vector3f> fit_size;
  // A user's malformed file can hang assimp or abort the process inside it
  // (seen with PLY files). Unless this is off, a file on disk (not one inside
  // an archive) is first read by assimp in a process of its own (the
  // datnav-mesh-check program, found beside the executable or through
  // $DATNAV_MESH_CHECK), once per file and process; a hang past
  // `time_limit_s` (seconds), a crash or a failure there becomes an Error
  // naming the file.
  bool isolate = true;
  double time_limit_s = 60;
  // Off: no texture image is decoded (the codec module is never loaded) and
  // every material keeps its base colour. Geometry, objects and everything
  // physics and visibility use are the same; for commands that never render.
  bool decode_textures = true;
};

// Checks a PLY file's header before assimp sees it (magic, format, known
// keywords, end_header present, element counts that fit the file's size);
// an Error names the file and the line. Files that are not PLY pass.
Expected<bool> check_ply_header(const std::string& path);

// A model with its own materials and textures (material indices are local to
// this import until add_model() merges them into a scene).
struct ImportedModel {
  Model model;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  // The file's node tree (assimp's scene graph: glTF nodes, OBJ objects and
  // groups, FBX models, ...), depth first with the root first, and for each
  // part of `model` the node whose mesh it is (parallel to model.parts).
  struct Node {
    std::string name;
    int parent = -1;  // index into nodes; -1 for the root
  };
  std::vector<Node> nodes;
  std::vector<int> part_nodes;
};

// Runs import_mesh's isolated check (ImportOptions::isolate) for many files
// on disk at once, in one process of the check program; a file on which it
// crashes or hangs gets that error and a new process goes on with the rest.
// The results are remembered for import_mesh. A scene loader calls it with
// every mesh of a scene first: one process start (about 15 ms) per scene
// instead of per mesh. `time_limit_s` is per file, in seconds.
void precheck_meshes(const std::vector<std::string>& paths, double time_limit_s = 60);

// Reads a mesh file. `path` is a file, or "ARCHIVE!/inner/path" for a file
// inside a zip archive (Sweet Home 3D .sh3f / .zip): the MTL and textures it
// refers to are read from the same archive. Fails with a message naming the
// file for: missing file, unreadable format, no triangles, non-finite vertices.
Expected<ImportedModel> import_mesh(const std::string& path, const ImportOptions& options);

// Splits "archive.sh3f!/inner/path.obj" into ("archive.sh3f", "inner/path.obj");
// returns false for a plain path.
bool split_archive_path(const std::string& path, std::string& archive, std::string& inner);

}  // namespace datnav
