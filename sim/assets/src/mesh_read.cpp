#include "mesh_read.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>

namespace datnav::detail {
namespace {

namespace fs = std::filesystem;

// A PLY file is read in two steps so that a malformed one is refused before
// any post-processing touches it: ReadFile runs only assimp's own validator
// (faces whose indices pass the vertex count: the SEGVs of
// tests/fuzz/crashes/ply, in assimp's scene preprocessing), then
// read_checked() refuses empty faces (the ai_assert aborts in
// TriangulateProcess) and non-finite vertices, and only then are the faces
// triangulated and sorted. Other formats are triangulated and sorted inside
// ReadFile as before: assimp's validator refuses OBJ files that mix lines
// and faces (its OBJ reader leaves the LINE flag out of mPrimitiveTypes),
// which the sort by primitive type strips. Vertices are joined last in both
// cases (joining would merge NaNs away silently).
constexpr unsigned kPlyReadFlags = aiProcess_ValidateDataStructure;
constexpr unsigned kPlyPostFlags = aiProcess_Triangulate | aiProcess_SortByPType |
                                   aiProcess_JoinIdenticalVertices | aiProcess_GenSmoothNormals;
constexpr unsigned kReadFlags = aiProcess_Triangulate | aiProcess_SortByPType;
constexpr unsigned kPostFlags = aiProcess_JoinIdenticalVertices | aiProcess_GenSmoothNormals;

// Whether `file` (a path, or a name inside an archive) is read as PLY: the
// magic first line of a file on disk, else the extension.
bool is_ply(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (in) {
    char head[4] = {};
    in.read(head, 4);
    return in.gcount() == 4 && std::string(head, 3) == "ply" &&
           (head[3] == '\n' || head[3] == '\r');
  }
  std::string extension = fs::path(file).extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return extension == ".ply";
}

}  // namespace

void configure(Assimp::Importer& importer) {
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
}

std::optional<Error> read_checked(Assimp::Importer& importer, const std::string& file,
                                  const std::string& path) {
  const bool ply = is_ply(file);
  const aiScene* ai = importer.ReadFile(file, ply ? kPlyReadFlags : kReadFlags);
  if (!ai || !ai->mRootNode) {
    return make_error(path, std::string("assimp could not read it: ") + importer.GetErrorString());
  }
  for (unsigned m = 0; m < ai->mNumMeshes; ++m) {
    const aiMesh& mesh = *ai->mMeshes[m];
    const std::string name = "mesh '" + std::string(mesh.mName.C_Str()) + "'";
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D& p = mesh.mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        return make_error(
            path, name + " vertex " + std::to_string(v) + " is not finite (NaN or infinity)");
      }
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices == 0 || !face.mIndices)
        return make_error(path, name + " face " + std::to_string(f) + " has no vertices");
      for (unsigned i = 0; i < face.mNumIndices; ++i) {
        if (face.mIndices[i] >= mesh.mNumVertices)
          return make_error(path, name + " face " + std::to_string(f) + " refers to vertex " +
                                      std::to_string(face.mIndices[i]) + " of " +
                                      std::to_string(mesh.mNumVertices));
      }
    }
  }
  if (!importer.ApplyPostProcessing(ply ? kPlyPostFlags : kPostFlags))
    return make_error(path,
                      std::string("assimp post-processing failed: ") + importer.GetErrorString());
  return std::nullopt;
}

}  // namespace datnav::detail
