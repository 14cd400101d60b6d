#include "datnav/scenes/primitive_room.h"
#include "datnav/base/file_io.h"
#include "datnav/base/image_codec.h"

#include <assimp/material.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Exporter.hpp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace datnav::scenes {
namespace {

namespace fs = std::filesystem;

struct Builder {
  Scene scene;
  int material(const std::string& name, float r, float g, float b) {
    Material m;
    m.name = name;
    m.base_color = {r, g, b, 1};
    scene.materials.push_back(m);
    return static_cast<int>(scene.materials.size()) - 1;
  }
  // A box model with its pivot at the base centre, placed at (x, y, z).
  int box(const std::string& name, Eigen::Vector3f size, int mat) {
    Model model = make_box_model(size, {0, size.y() / 2, 0}, mat, name);
    scene.models.push_back(std::move(model));
    return static_cast<int>(scene.models.size()) - 1;
  }
  void architecture(int model, const Eigen::Vector3f& at) {
    ArchitecturePiece piece;
    piece.model = model;
    piece.transform = Eigen::Translation3f(at);
    scene.architecture.push_back(piece);
  }
  int object(const std::string& id, const std::string& category, int model,
             const Eigen::Vector3f& at, bool is_static = true, int parent = -1, float yaw_deg = 0) {
    SceneObject o;
    o.id = id;
    o.category = category;
    o.model = model;
    o.transform = Eigen::Translation3f(at) *
                  Eigen::AngleAxisf(yaw_deg * float(M_PI) / 180.0f, Eigen::Vector3f::UnitY());
    o.is_static = is_static;
    o.parent = parent;
    scene.objects.push_back(o);
    return static_cast<int>(scene.objects.size()) - 1;
  }
};

}  // namespace

Scene make_primitive_room(const PrimitiveRoomConfig& c) {
  Builder b;
  b.scene.name = c.furnished ? "primitive_living_room" : "primitive_room";
  b.scene.room_type = "living_room";
  const int floor_mat = b.material("floor", 0.55f, 0.42f, 0.30f);
  const int wall_mat = b.material("wall", 0.85f, 0.83f, 0.78f);
  const float t = c.wall_thickness;
  const float w = c.width, d = c.depth, h = c.wall_height;
  b.architecture(b.box("floor", {w + 2 * t, t, d + 2 * t}, floor_mat), {w / 2, -t, d / 2});
  b.architecture(b.box("wall_x", {t, h, d + 2 * t}, wall_mat), {-t / 2, 0, d / 2});
  b.architecture(b.scene.models.size() - 1, {w + t / 2, 0, d / 2});
  b.architecture(b.box("wall_z", {w, h, t}, wall_mat), {w / 2, 0, -t / 2});
  b.architecture(b.scene.models.size() - 1, {w / 2, 0, d + t / 2});
  if (c.ceiling)
    b.architecture(b.box("ceiling", {w + 2 * t, t, d + 2 * t}, wall_mat), {w / 2, h, d / 2});
  if (c.furnished) {
    const int wood = b.material("wood", 0.45f, 0.30f, 0.18f);
    const int fabric = b.material("fabric", 0.25f, 0.35f, 0.55f);
    const int dark = b.material("dark", 0.08f, 0.08f, 0.10f);
    const int metal = b.material("metal", 0.7f, 0.7f, 0.72f);
    const int red = b.material("red", 0.75f, 0.15f, 0.12f);
    const int green = b.material("green", 0.2f, 0.6f, 0.25f);
    const int paper = b.material("paper", 0.9f, 0.9f, 0.85f);
    // Sofa against the west wall, TV stand with television facing it.
    b.object("Sofa_0", "Sofa", b.box("sofa", {0.9f, 0.8f, 2.0f}, fabric), {0.45f, 0, d / 2});
    const int stand = b.object("TVStand_0", "TVStand", b.box("tv_stand", {0.45f, 0.5f, 1.4f}, wood),
                               {w - 0.225f, 0, d / 2});
    b.object("Television_0", "Television", b.box("television", {0.08f, 0.6f, 1.0f}, dark),
             {w - 0.2f, 0.5f, d / 2}, true, stand);
    const int table =
        b.object("CoffeeTable_0", "CoffeeTable", b.box("coffee_table", {0.6f, 0.45f, 1.0f}, wood),
                 {w / 2 - 0.3f, 0, d / 2});
    b.object("RemoteControl_0", "RemoteControl", b.box("remote", {0.05f, 0.02f, 0.16f}, dark),
             {w / 2 - 0.3f, 0.45f, d / 2 + 0.2f}, false, table);
    b.object("Book_0", "Book", b.box("book", {0.16f, 0.03f, 0.22f}, red),
             {w / 2 - 0.25f, 0.45f, d / 2 - 0.25f}, false, table);
    // Desk with laptop and desk lamp in the north-east corner, a chair in front.
    const int desk = b.object("Desk_0", "Desk", b.box("desk", {1.2f, 0.75f, 0.6f}, wood),
                              {w - 0.9f, 0, d - 0.3f});
    b.object("Laptop_0", "Laptop", b.box("laptop", {0.34f, 0.02f, 0.24f}, metal),
             {w - 1.0f, 0.75f, d - 0.3f}, false, desk);
    b.object("DeskLamp_0", "DeskLamp", b.box("desk_lamp", {0.12f, 0.4f, 0.12f}, paper),
             {w - 0.45f, 0.75f, d - 0.2f}, false, desk);
    b.object("Chair_0", "Chair", b.box("chair", {0.45f, 0.9f, 0.45f}, wood),
             {w - 1.0f, 0, d - 0.95f});
    b.object("CellPhone_0", "CellPhone", b.box("cell_phone", {0.07f, 0.01f, 0.14f}, dark),
             {w - 1.3f, 0.75f, d - 0.35f}, false, desk);
    b.object("FloorLamp_0", "FloorLamp", b.box("floor_lamp", {0.3f, 1.6f, 0.3f}, paper),
             {0.35f, 0, 0.35f});
    b.object("GarbageCan_0", "GarbageCan", b.box("garbage_can", {0.3f, 0.4f, 0.3f}, green),
             {w - 0.3f, 0, 0.3f});
    b.object("LightSwitch_0", "LightSwitch", b.box("light_switch", {0.08f, 0.12f, 0.02f}, paper),
             {1.0f, 1.2f, 0.01f});
    b.object("Shelf_0", "Shelf", b.box("shelf", {1.0f, 1.8f, 0.35f}, wood), {2.5f, 0, 0.175f});
    b.scene.agent_start = Eigen::Vector2f(w / 2, 1.5f);
  } else {
    b.scene.agent_start = Eigen::Vector2f(w / 2, d / 2);
  }
  b.scene.compute_bounds();
  return std::move(b.scene);
}

namespace {

// A texture as image file bytes for a GLB: JPEG (OpenCV's default quality, 95) when it is
// opaque, PNG when it has transparent texels. Both encoders are deterministic,
// so the same texture gives the same bytes.
Expected<std::vector<unsigned char>> encode_texture(const Texture& texture, std::string& format) {
  bool opaque = true;
  std::vector<std::uint8_t> bgra(texture.rgba.size());
  for (std::size_t i = 0; i + 3 < texture.rgba.size(); i += 4) {
    bgra[i] = texture.rgba[i + 2];
    bgra[i + 1] = texture.rgba[i + 1];
    bgra[i + 2] = texture.rgba[i];
    bgra[i + 3] = texture.rgba[i + 3];
    opaque = opaque && texture.rgba[i + 3] == 255;
  }
  std::vector<std::uint8_t> bgr;
  ImageView view{bgra.data(), texture.width, texture.height, 4, 1, std::size_t(texture.width) * 4};
  if (opaque) {
    bgr.reserve(bgra.size() / 4 * 3);
    for (std::size_t i = 0; i + 3 < bgra.size(); i += 4) {
      bgr.insert(bgr.end(), {bgra[i], bgra[i + 1], bgra[i + 2]});
    }
    view = {bgr.data(), texture.width, texture.height, 3, 1, std::size_t(texture.width) * 3};
  }
  format = opaque ? "jpg" : "png";
  std::vector<unsigned char> bytes;
  auto encoded = encode_image(view, opaque ? ".jpg" : ".png", bytes);
  if (!encoded) return encoded.error();
  if (!*encoded) return make_error(texture.source, "the image encoder declined the texture");
  return bytes;
}

// One model as an assimp scene (assimp owns and frees every array). A part
// with uvs whose material has a texture gets it embedded ("*N", once per
// texture) as its base colour and diffuse texture.
Expected<std::unique_ptr<aiScene>> to_ai_scene(const Scene& scene, const Model& model) {
  auto ai = std::make_unique<aiScene>();
  ai->mRootNode = new aiNode("root");
  ai->mNumMeshes = static_cast<unsigned>(model.parts.size());
  ai->mMeshes = new aiMesh*[ai->mNumMeshes];
  ai->mNumMaterials = ai->mNumMeshes;
  ai->mMaterials = new aiMaterial*[ai->mNumMaterials];
  ai->mRootNode->mNumMeshes = ai->mNumMeshes;
  ai->mRootNode->mMeshes = new unsigned[ai->mNumMeshes];
  std::vector<int> embedded;  // scene texture of each embedded texture
  for (unsigned m = 0; m < ai->mNumMeshes; ++m) {
    ai->mMeshes[m] = nullptr;
    ai->mMaterials[m] = nullptr;
  }
  for (unsigned m = 0; m < ai->mNumMeshes; ++m) {
    const MeshPart& part = model.parts[m];
    const Material& src = scene.materials[part.material];
    const bool textured = src.texture >= 0 && src.texture < int(scene.textures.size()) &&
                          scene.textures[src.texture].width > 0 &&
                          part.uvs.size() == part.positions.size();
    auto* mesh = new aiMesh();
    ai->mMeshes[m] = mesh;
    mesh->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
    mesh->mMaterialIndex = m;
    mesh->mNumVertices = static_cast<unsigned>(part.positions.size());
    mesh->mVertices = new aiVector3D[mesh->mNumVertices];
    mesh->mNormals = new aiVector3D[mesh->mNumVertices];
    if (textured) {
      mesh->mTextureCoords[0] = new aiVector3D[mesh->mNumVertices];
      mesh->mNumUVComponents[0] = 2;
    }
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      mesh->mVertices[v] =
          aiVector3D(part.positions[v].x(), part.positions[v].y(), part.positions[v].z());
      mesh->mNormals[v] = aiVector3D(part.normals[v].x(), part.normals[v].y(), part.normals[v].z());
      // assimp's convention, which import_mesh reads back unchanged: v = 0 at
      // the image's bottom row (the glTF exporter writes 1 - v, its importer
      // undoes that).
      if (textured) mesh->mTextureCoords[0][v] = aiVector3D(part.uvs[v].x(), part.uvs[v].y(), 0);
    }
    mesh->mNumFaces = static_cast<unsigned>(part.triangle_count());
    mesh->mFaces = new aiFace[mesh->mNumFaces];
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      mesh->mFaces[f].mNumIndices = 3;
      mesh->mFaces[f].mIndices =
          new unsigned[3]{part.indices[3 * f], part.indices[3 * f + 1], part.indices[3 * f + 2]};
    }
    ai->mRootNode->mMeshes[m] = m;
    auto* material = new aiMaterial();
    ai->mMaterials[m] = material;
    aiString name(src.name);
    material->AddProperty(&name, AI_MATKEY_NAME);
    aiColor4D colour(src.base_color[0], src.base_color[1], src.base_color[2], src.base_color[3]);
    material->AddProperty(&colour, 1, AI_MATKEY_BASE_COLOR);
    material->AddProperty(&colour, 1, AI_MATKEY_COLOR_DIFFUSE);
    if (textured) {
      auto it = std::find(embedded.begin(), embedded.end(), src.texture);
      if (it == embedded.end()) it = embedded.insert(embedded.end(), src.texture);
      aiString reference("*" + std::to_string(it - embedded.begin()));
      material->AddProperty(&reference, AI_MATKEY_TEXTURE(aiTextureType_BASE_COLOR, 0));
      material->AddProperty(&reference, AI_MATKEY_TEXTURE(aiTextureType_DIFFUSE, 0));
    }
  }
  if (!embedded.empty()) {
    ai->mNumTextures = static_cast<unsigned>(embedded.size());
    ai->mTextures = new aiTexture*[ai->mNumTextures]();
    for (std::size_t t = 0; t < embedded.size(); ++t) {
      std::string format;
      auto bytes = encode_texture(scene.textures[embedded[t]], format);
      if (!bytes) return bytes.error();
      auto* texture = new aiTexture();
      ai->mTextures[t] = texture;
      texture->mWidth = static_cast<unsigned>(bytes->size());  // mHeight 0: compressed bytes
      texture->mHeight = 0;
      std::snprintf(texture->achFormatHint, sizeof(texture->achFormatHint), "%s", format.c_str());
      texture->pcData = new aiTexel[(bytes->size() + sizeof(aiTexel) - 1) / sizeof(aiTexel)];
      std::memcpy(texture->pcData, bytes->data(), bytes->size());
    }
  }
  return ai;
}

nlohmann::json transform_json(const Eigen::Affine3f& t) {
  const Eigen::Vector3f p = t.translation();
  Eigen::Matrix3f rotation, scaling;
  t.computeRotationScaling(&rotation, &scaling);
  const Eigen::Quaternionf q(rotation);
  return {{"position", {p.x(), p.y(), p.z()}},
          {"rotation", {q.x(), q.y(), q.z(), q.w()}},
          {"scale", {scaling(0, 0), scaling(1, 1), scaling(2, 2)}}};
}

}  // namespace

Expected<std::string> write_scene_folder(const Scene& scene, const std::string& folder) {
  return write_scene_folder(scene, folder, SceneFolderExtras{});
}

Expected<std::string> write_scene_folder(const Scene& scene, const std::string& folder,
                                         const SceneFolderExtras& extras) {
  std::error_code ec;
  fs::create_directories(fs::path(folder) / "meshes", ec);
  if (ec) return make_error(folder, "cannot create the folder: " + ec.message());
  std::vector<std::string> files;
  for (std::size_t i = 0; i < scene.models.size(); ++i) {
    const std::string name = "meshes/" + std::to_string(i) + "_" +
                             fs::path(scene.models[i].source).stem().string() + ".glb";
    auto ai = to_ai_scene(scene, scene.models[i]);
    if (!ai) return ai.error();
    Assimp::Exporter exporter;
    const fs::path out = fs::path(folder) / name;
    if (exporter.Export(ai->get(), "glb2", out.string()) != AI_SUCCESS) {
      return make_error(out.string(),
                        std::string("assimp could not export: ") + exporter.GetErrorString());
    }
    files.push_back(name);
  }
  nlohmann::json j;
  j["format"] = "datnav-scene/1";
  j["name"] = scene.name;
  if (scene.room_type) j["room_type"] = *scene.room_type;
  j["up_axis"] = "y";
  j["unit_scale"] = 1.0;
  j["architecture"] = nlohmann::json::array();
  for (const auto& piece : scene.architecture) {
    j["architecture"].push_back(
        {{"mesh", files[piece.model]}, {"transform", transform_json(piece.transform)}});
  }
  j["objects"] = nlohmann::json::array();
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& o = scene.objects[i];
    nlohmann::json entry = {{"id", o.id},
                            {"category", o.category},
                            {"mesh", files[o.model]},
                            {"transform", transform_json(o.transform)},
                            {"static", o.is_static}};
    entry["parent"] =
        o.parent >= 0 ? nlohmann::json(scene.objects[o.parent].id) : nlohmann::json(nullptr);
    if (i < extras.object_source.size()) entry["source"] = extras.object_source[i];
    if (i < extras.object_license.size()) entry["license"] = extras.object_license[i];
    j["objects"].push_back(entry);
  }
  if (scene.agent_start) j["agent_start"] = {scene.agent_start->x(), scene.agent_start->y()};
  for (const auto& [key, text] :
       {std::pair<const char*, const std::string&>{"metadata", extras.metadata_json},
        {"attribution", extras.attribution_json}}) {
    if (text.empty()) continue;
    auto parsed = nlohmann::json::parse(text, nullptr, false);
    if (parsed.is_discarded()) return make_error(folder, std::string(key) + " is not valid JSON");
    j[key] = std::move(parsed);
  }
  const fs::path json_path = fs::path(folder) / "scene.json";
  auto written = write_file_atomic(json_path.string(), j.dump(2) + "\n");
  if (!written) return written.error();
  return json_path.string();
}

}  // namespace datnav::scenes
