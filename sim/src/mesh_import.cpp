#include "datnav/sim/mesh_import.h"

#include <assimp/DefaultIOSystem.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "zip_io.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;

Eigen::Matrix4f to_eigen(const aiMatrix4x4& m) {
  Eigen::Matrix4f out;
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3,
      m.d4;
  return out;
}

// Decodes an image file's bytes to RGBA; false when OpenCV cannot read them.
bool decode_texture(const void* data, std::size_t size, Texture& out) {
  const cv::Mat raw(1, static_cast<int>(size), CV_8UC1, const_cast<void*>(data));
  cv::Mat image = cv::imdecode(raw, cv::IMREAD_UNCHANGED);
  if (image.empty()) return false;
  if (image.depth() != CV_8U) image.convertTo(image, CV_8U, 1.0 / 256.0);
  cv::Mat rgba;
  switch (image.channels()) {
    case 1:
      cv::cvtColor(image, rgba, cv::COLOR_GRAY2RGBA);
      break;
    case 3:
      cv::cvtColor(image, rgba, cv::COLOR_BGR2RGBA);
      break;
    case 4:
      cv::cvtColor(image, rgba, cv::COLOR_BGRA2RGBA);
      break;
    default:
      return false;
  }
  out.width = rgba.cols;
  out.height = rgba.rows;
  out.rgba.assign(rgba.datastart, rgba.dataend);
  return true;
}

struct ImportContext {
  const aiScene* ai = nullptr;
  std::string path;       // as given, for messages
  std::string directory;  // for resolving texture paths (inside the archive or on disk)
  detail::ZipIOSystem* zip = nullptr;
  std::map<std::string, int> texture_index;  // resolved path -> texture
  ImportedModel out;
};

int load_texture(ImportContext& ctx, const std::string& reference) {
  if (reference.empty()) return -1;
  if (const auto it = ctx.texture_index.find(reference); it != ctx.texture_index.end()) {
    return it->second;
  }
  Texture texture;
  bool ok = false;
  if (const aiTexture* embedded = ctx.ai->GetEmbeddedTexture(reference.c_str())) {
    texture.source = "<embedded " + reference + "> in " + ctx.path;
    if (embedded->mHeight == 0) {
      ok = decode_texture(embedded->pcData, embedded->mWidth, texture);
    } else {
      texture.width = static_cast<int>(embedded->mWidth);
      texture.height = static_cast<int>(embedded->mHeight);
      texture.rgba.reserve(std::size_t(texture.width) * texture.height * 4);
      for (unsigned i = 0; i < embedded->mWidth * embedded->mHeight; ++i) {
        const aiTexel& t = embedded->pcData[i];
        texture.rgba.insert(texture.rgba.end(), {t.r, t.g, t.b, t.a});
      }
      ok = true;
    }
  } else {
    std::string file = reference;
    std::replace(file.begin(), file.end(), '\\', '/');
    std::vector<char> bytes;
    if (ctx.zip) {
      const std::string inner = detail::normalise_zip_path(ctx.directory + "/" + file);
      ok = ctx.zip->read(inner, bytes);
      texture.source = ctx.path.substr(0, ctx.path.find('!')) + "!/" + inner;
    } else {
      const fs::path resolved =
          fs::path(file).is_absolute() ? fs::path(file) : fs::path(ctx.directory) / file;
      texture.source = resolved.string();
      std::FILE* f = std::fopen(texture.source.c_str(), "rb");
      if (f) {
        char buffer[1 << 16];
        std::size_t n;
        while ((n = std::fread(buffer, 1, sizeof buffer, f)) > 0)
          bytes.insert(bytes.end(), buffer, buffer + n);
        std::fclose(f);
        ok = true;
      }
    }
    ok = ok && decode_texture(bytes.data(), bytes.size(), texture);
  }
  // A missing or unreadable texture is not fatal: the material keeps its base
  // colour (real model packs often reference textures they do not ship).
  const int index = ok ? static_cast<int>(ctx.out.textures.size()) : -1;
  if (ok) ctx.out.textures.push_back(std::move(texture));
  ctx.texture_index[reference] = index;
  return index;
}

Material convert_material(ImportContext& ctx, const aiMaterial& m) {
  Material material;
  aiString name;
  if (m.Get(AI_MATKEY_NAME, name) == AI_SUCCESS) material.name = name.C_Str();
  aiColor4D colour;
  if (m.Get(AI_MATKEY_BASE_COLOR, colour) == AI_SUCCESS ||
      m.Get(AI_MATKEY_COLOR_DIFFUSE, colour) == AI_SUCCESS) {
    material.base_color = {colour.r, colour.g, colour.b, colour.a};
  }
  float opacity = 1;
  if (m.Get(AI_MATKEY_OPACITY, opacity) == AI_SUCCESS && opacity < material.base_color[3]) {
    material.base_color[3] = opacity;
  }
  aiString texture;
  if (m.GetTexture(aiTextureType_BASE_COLOR, 0, &texture) == AI_SUCCESS ||
      m.GetTexture(aiTextureType_DIFFUSE, 0, &texture) == AI_SUCCESS) {
    material.texture = load_texture(ctx, texture.C_Str());
  }
  return material;
}

// Appends the meshes of `node` and its children, transformed to the model frame.
Error* walk(ImportContext& ctx, const aiNode& node, const Eigen::Matrix4f& parent,
            const Eigen::Matrix4f& axis_and_scale, Error& error) {
  const Eigen::Matrix4f local = parent * to_eigen(node.mTransformation);
  const Eigen::Matrix4f full = axis_and_scale * local;
  const Eigen::Matrix3f linear = full.topLeftCorner<3, 3>();
  const Eigen::Matrix3f normal_matrix = linear.inverse().transpose();
  for (unsigned k = 0; k < node.mNumMeshes; ++k) {
    const aiMesh& mesh = *ctx.ai->mMeshes[node.mMeshes[k]];
    if (!(mesh.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    MeshPart part;
    part.material = static_cast<int>(mesh.mMaterialIndex);
    part.positions.reserve(mesh.mNumVertices);
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D& p = mesh.mVertices[v];
      const Eigen::Vector4f q = full * Eigen::Vector4f(p.x, p.y, p.z, 1);
      part.positions.push_back(q.head<3>());
      Eigen::Vector3f n(0, 1, 0);
      if (mesh.mNormals) {
        const aiVector3D& a = mesh.mNormals[v];
        n = normal_matrix * Eigen::Vector3f(a.x, a.y, a.z);
        if (!n.allFinite() || n.norm() < 1e-12f) n = Eigen::Vector3f(0, 1, 0);
        n.normalize();
      }
      part.normals.push_back(n);
      if (mesh.mTextureCoords[0]) {
        const aiVector3D& t = mesh.mTextureCoords[0][v];
        part.uvs.emplace_back(t.x, t.y);
      }
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;
      part.indices.insert(part.indices.end(),
                          {face.mIndices[0], face.mIndices[1], face.mIndices[2]});
    }
    // A mirroring node transform (negative determinant) flips the winding.
    if (linear.determinant() < 0) {
      for (std::size_t i = 0; i + 2 < part.indices.size(); i += 3)
        std::swap(part.indices[i + 1], part.indices[i + 2]);
    }
    if (!part.indices.empty()) ctx.out.model.parts.push_back(std::move(part));
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) {
    if (Error* e = walk(ctx, *node.mChildren[c], local, axis_and_scale, error)) return e;
  }
  return nullptr;
}

}  // namespace

bool split_archive_path(const std::string& path, std::string& archive, std::string& inner) {
  const auto bang = path.find('!');
  if (bang == std::string::npos) return false;
  archive = path.substr(0, bang);
  inner = detail::normalise_zip_path(path.substr(bang + 1));
  return true;
}

Expected<ImportedModel> import_mesh(const std::string& path, const ImportOptions& options) {
  if (!(options.unit_scale > 0) || !std::isfinite(options.unit_scale)) {
    return make_error(path, "unit_scale must be a positive number");
  }
  Assimp::Importer importer;
  ImportContext ctx;
  ctx.path = path;
  std::string archive, inner;
  std::string file_to_read = path;
  if (split_archive_path(path, archive, inner)) {
    if (!fs::is_regular_file(archive)) return make_error(archive, "archive not found");
    auto zip = std::make_unique<detail::ZipIOSystem>(archive);
    if (!zip->is_open()) return make_error(archive, "not a readable zip archive");
    if (!zip->Exists(inner.c_str())) return make_error(path, "no such file inside the archive");
    ctx.zip = zip.get();
    ctx.directory = fs::path(inner).parent_path().string();
    file_to_read = inner;
    importer.SetIOHandler(zip.release());  // the importer owns it from here
  } else {
    if (!fs::exists(path)) return make_error(path, "mesh file not found");
    if (!fs::is_regular_file(path)) return make_error(path, "not a regular file");
    ctx.directory = fs::path(path).parent_path().string();
  }
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // Vertices are checked before JoinIdenticalVertices, which silently merges NaNs away.
  ctx.ai = importer.ReadFile(file_to_read, aiProcess_Triangulate | aiProcess_SortByPType);
  if (!ctx.ai || !ctx.ai->mRootNode) {
    return make_error(path, std::string("assimp could not read it: ") + importer.GetErrorString());
  }
  for (unsigned m = 0; m < ctx.ai->mNumMeshes; ++m) {
    const aiMesh& mesh = *ctx.ai->mMeshes[m];
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D& p = mesh.mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        return make_error(path, "mesh '" + std::string(mesh.mName.C_Str()) + "' vertex " +
                                    std::to_string(v) + " is not finite (NaN or infinity)");
      }
    }
  }
  ctx.ai =
      importer.ApplyPostProcessing(aiProcess_JoinIdenticalVertices | aiProcess_GenSmoothNormals);
  if (!ctx.ai)
    return make_error(path,
                      std::string("assimp post-processing failed: ") + importer.GetErrorString());
  for (unsigned i = 0; i < ctx.ai->mNumMaterials; ++i) {
    ctx.out.materials.push_back(convert_material(ctx, *ctx.ai->mMaterials[i]));
  }
  Eigen::Matrix4f axis_and_scale = Eigen::Matrix4f::Identity();
  if (options.up == UpAxis::Z) {
    // (x, y, z) -> (x, z, -y): the file's +z becomes +y, a proper rotation.
    axis_and_scale << 1, 0, 0, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1;
  }
  axis_and_scale.topLeftCorner<3, 3>() =
      options.model_rotation * axis_and_scale.topLeftCorner<3, 3>() * options.unit_scale;
  Error error;
  if (walk(ctx, *ctx.ai->mRootNode, Eigen::Matrix4f::Identity(), axis_and_scale, error)) {
    return error;
  }
  Model& model = ctx.out.model;
  model.source = path;
  if (model.triangle_count() == 0) return make_error(path, "the mesh has no triangles");
  for (const auto& part : model.parts) {
    for (const auto& p : part.positions) model.bounds.extend(p);
  }
  if (options.fit_size) {
    const Eigen::Vector3f size = model.bounds.sizes();
    if (!(options.fit_size->minCoeff() > 0) || !(size.minCoeff() > 1e-9f)) {
      return make_error(path, "cannot fit a flat or empty model to a size");
    }
    const Eigen::Vector3f factor = options.fit_size->cwiseQuotient(size);
    for (auto& part : model.parts) {
      for (auto& p : part.positions) p = p.cwiseProduct(factor);
      // Normals transform with the inverse scale.
      for (auto& n : part.normals) n = n.cwiseQuotient(factor).normalized();
    }
    model.bounds = Eigen::AlignedBox3f(model.bounds.min().cwiseProduct(factor),
                                       model.bounds.max().cwiseProduct(factor));
  }
  if (options.pivot_at_base) {
    const Eigen::Vector3f centre = model.bounds.center();
    const Eigen::Vector3f shift(-centre.x(), -model.bounds.min().y(), -centre.z());
    for (auto& part : model.parts) {
      for (auto& p : part.positions) p += shift;
    }
    model.bounds.translate(shift);
  }
  for (const auto& part : model.parts) {
    if (part.material < 0 || part.material >= static_cast<int>(ctx.out.materials.size())) {
      return make_error(path, "a mesh refers to a material that does not exist");
    }
  }
  return std::move(ctx.out);
}

}  // namespace datnav
