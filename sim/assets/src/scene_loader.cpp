#include "datnav/assets/scene_loader.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <tuple>
#include <vector>

#include "datnav/base/categories.h"
#include "datnav/base/file_io.h"
#include "datnav/base/json_checked.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Collects the first error of a parse; each check names the JSON location.
struct Parser {
  std::string file;
  std::string base_dir;
  Scene scene;
  UpAxis default_up = UpAxis::Y;
  float default_scale = 1.0f;
  bool decode_textures = true;
  std::map<std::tuple<std::string, int, float, bool>, int> model_cache;
  std::optional<Error> error;

  bool fail(const std::string& where, const std::string& what) {
    if (!error) error = make_error(file, where + ": " + what);
    return false;
  }

  bool check_keys(const json& j, const std::string& where, const std::set<std::string>& allowed) {
    if (!j.is_object()) return fail(where, "must be a JSON object");
    for (const auto& [key, value] : j.items()) {
      if (!allowed.count(key)) return fail(where, "unknown field \"" + key + "\"");
    }
    return true;
  }

  bool read_number(const json& j, const std::string& where, float& out) {
    if (!j.is_number()) return fail(where, "must be a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) return fail(where, "must be finite");
    if (std::abs(v) > std::numeric_limits<float>::max())
      return fail(where, "number " + j.dump() + " is out of range");
    out = static_cast<float>(v);
    return true;
  }

  bool read_vector(const json& j, const std::string& where, int n, float* out) {
    if (!j.is_array() || static_cast<int>(j.size()) != n) {
      return fail(where, "must be an array of " + std::to_string(n) + " numbers");
    }
    for (int i = 0; i < n; ++i) {
      if (!read_number(j[i], where + "[" + std::to_string(i) + "]", out[i])) return false;
    }
    return true;
  }

  bool read_up(const json& j, const std::string& where, UpAxis& out) {
    if (j == "y" || j == "Y") {
      out = UpAxis::Y;
    } else if (j == "z" || j == "Z") {
      out = UpAxis::Z;
    } else {
      return fail(where, "must be \"y\" or \"z\"");
    }
    return true;
  }

  bool read_transform(const json& j, const std::string& where, Eigen::Affine3f& out) {
    out = Eigen::Affine3f::Identity();
    if (!check_keys(j, where, {"position", "yaw_deg", "rotation", "scale"})) return false;
    Eigen::Vector3f position = Eigen::Vector3f::Zero();
    Eigen::Quaternionf rotation = Eigen::Quaternionf::Identity();
    Eigen::Vector3f scale = Eigen::Vector3f::Ones();
    if (j.contains("position") &&
        !read_vector(j["position"], where + ".position", 3, position.data())) {
      return false;
    }
    if (j.contains("yaw_deg") && j.contains("rotation")) {
      return fail(where, "give either yaw_deg or rotation, not both");
    }
    if (j.contains("yaw_deg")) {
      float yaw = 0;
      if (!read_number(j["yaw_deg"], where + ".yaw_deg", yaw)) return false;
      rotation = Eigen::AngleAxisf(yaw * float(M_PI) / 180.0f, Eigen::Vector3f::UnitY());
    }
    if (j.contains("rotation")) {
      float q[4];
      if (!read_vector(j["rotation"], where + ".rotation (quaternion x, y, z, w)", 4, q))
        return false;
      rotation = Eigen::Quaternionf(q[3], q[0], q[1], q[2]);
      if (std::abs(rotation.norm() - 1.0f) > 1e-3f)
        return fail(where + ".rotation", "quaternion is not unit length");
      rotation.normalize();
    }
    if (j.contains("scale")) {
      if (j["scale"].is_number()) {
        float s = 1;
        if (!read_number(j["scale"], where + ".scale", s)) return false;
        scale.setConstant(s);
      } else if (!read_vector(j["scale"], where + ".scale", 3, scale.data())) {
        return false;
      }
      if (!(scale.minCoeff() > 0)) return fail(where + ".scale", "must be positive");
    }
    out.translate(position);
    out.rotate(rotation);
    out.scale(scale);
    return true;
  }

  // Loads (or reuses) the model of a mesh reference; -1 on error.
  int read_mesh(const json& entry, const std::string& where, bool pivot_at_base) {
    if (!entry.contains("mesh") || !entry["mesh"].is_string() ||
        entry["mesh"].get<std::string>().empty()) {
      fail(where, "needs a \"mesh\" file name");
      return -1;
    }
    ImportOptions options;
    options.up = default_up;
    options.unit_scale = default_scale;
    options.pivot_at_base = pivot_at_base;
    options.decode_textures = decode_textures;
    if (entry.contains("up_axis") && !read_up(entry["up_axis"], where + ".up_axis", options.up))
      return -1;
    if (entry.contains("unit_scale")) {
      if (!read_number(entry["unit_scale"], where + ".unit_scale", options.unit_scale)) return -1;
      if (!(options.unit_scale > 0)) {
        fail(where + ".unit_scale", "must be positive");
        return -1;
      }
    }
    std::string mesh = entry["mesh"].get<std::string>();
    std::string archive, inner;
    if (split_archive_path(mesh, archive, inner)) {
      if (fs::path(archive).is_relative())
        mesh = (fs::path(base_dir) / archive).string() + "!/" + inner;
    } else if (fs::path(mesh).is_relative()) {
      mesh = (fs::path(base_dir) / mesh).string();
    }
    const auto key =
        std::make_tuple(mesh, static_cast<int>(options.up), options.unit_scale, pivot_at_base);
    if (const auto it = model_cache.find(key); it != model_cache.end()) return it->second;
    auto imported = import_mesh(mesh, options);
    if (!imported) {
      fail(where, "mesh \"" + entry["mesh"].get<std::string>() + "\": " + imported.error().message);
      return -1;
    }
    const int index = add_model(scene, std::move(imported->model), std::move(imported->materials),
                                std::move(imported->textures));
    model_cache[key] = index;
    return index;
  }

  bool parse(const json& root) {
    if (!check_keys(root, "top level",
                    {"format", "name", "room_type", "target_set", "up_axis", "unit_scale",
                     "architecture", "objects", "agent_start", "attribution", "metadata"})) {
      return false;
    }
    if (root.contains("format") && root["format"] != "datnav-scene/1") {
      return fail("format", "expected \"datnav-scene/1\"");
    }
    scene.name = root.value("name", fs::path(base_dir).filename().string());
    if (root.contains("room_type")) {
      if (!root["room_type"].is_string() ||
          !is_scene_room_type(root["room_type"].get<std::string>())) {
        return fail("room_type",
                    "must be one of kitchen, living_room, bedroom, bathroom, apartment");
      }
      scene.room_type = root["room_type"].get<std::string>();
    }
    if (root.contains("target_set")) {
      if (!root["target_set"].is_string() ||
          !find_target_set(root["target_set"].get<std::string>())) {
        return fail("target_set", "must be one of " + target_set_names());
      }
      scene.target_set = root["target_set"].get<std::string>();
    }
    if (root.contains("up_axis") && !read_up(root["up_axis"], "up_axis", default_up)) return false;
    if (root.contains("unit_scale")) {
      if (!read_number(root["unit_scale"], "unit_scale", default_scale)) return false;
      if (!(default_scale > 0)) return fail("unit_scale", "must be positive");
    }
    if (!root.contains("architecture") || !root["architecture"].is_array()) {
      return fail("architecture", "must be an array of {mesh, transform}");
    }
    for (std::size_t i = 0; i < root["architecture"].size(); ++i) {
      const json& entry = root["architecture"][i];
      const std::string where = "architecture[" + std::to_string(i) + "]";
      if (!check_keys(entry, where, {"mesh", "transform", "up_axis", "unit_scale"})) return false;
      ArchitecturePiece piece;
      piece.model = read_mesh(entry, where, false);
      if (piece.model < 0) return false;
      if (entry.contains("transform") &&
          !read_transform(entry["transform"], where + ".transform", piece.transform)) {
        return false;
      }
      scene.architecture.push_back(piece);
    }
    const json objects = root.value("objects", json::array());
    if (!objects.is_array()) return fail("objects", "must be an array");
    std::vector<std::string> parents;
    for (std::size_t i = 0; i < objects.size(); ++i) {
      const json& entry = objects[i];
      std::string where = "objects[" + std::to_string(i) + "]";
      if (!check_keys(entry, where,
                      {"id", "category", "mesh", "transform", "static", "parent", "up_axis",
                       "unit_scale", "pivot", "source", "license"})) {
        return false;
      }
      SceneObject object;
      if (!entry.contains("id") || !entry["id"].is_string() ||
          entry["id"].get<std::string>().empty()) {
        return fail(where, "needs a non-empty string \"id\"");
      }
      object.id = entry["id"].get<std::string>();
      where += " (\"" + object.id + "\")";
      if (scene.find_object(object.id) >= 0) return fail(where, "duplicate id");
      if (!entry.contains("category") || !entry["category"].is_string()) {
        return fail(where, "needs a string \"category\"");
      }
      object.category = entry["category"].get<std::string>();
      if (!is_known_category(object.category)) {
        const std::string hint = suggest_category(object.category);
        return fail(where, "unknown category \"" + object.category + "\"" +
                               (hint.empty() ? "" : " (did you mean \"" + hint + "\"?)"));
      }
      if (entry.contains("static")) {
        if (!entry["static"].is_boolean()) return fail(where + ".static", "must be true or false");
        object.is_static = entry["static"].get<bool>();
      }
      bool pivot_at_base = false;
      if (entry.contains("pivot")) {
        if (entry["pivot"] == "base") {
          pivot_at_base = true;
        } else if (entry["pivot"] != "file") {
          return fail(where + ".pivot", "must be \"base\" or \"file\"");
        }
      }
      object.model = read_mesh(entry, where, pivot_at_base);
      if (object.model < 0) return false;
      if (entry.contains("transform") &&
          !read_transform(entry["transform"], where + ".transform", object.transform)) {
        return false;
      }
      std::string parent;
      if (entry.contains("parent") && !entry["parent"].is_null()) {
        if (!entry["parent"].is_string())
          return fail(where + ".parent", "must be an object id or null");
        parent = entry["parent"].get<std::string>();
      }
      parents.push_back(parent);
      scene.objects.push_back(std::move(object));
    }
    for (std::size_t i = 0; i < parents.size(); ++i) {
      if (parents[i].empty()) continue;
      const int p = scene.find_object(parents[i]);
      if (p < 0 || p == static_cast<int>(i)) {
        return fail("objects[" + std::to_string(i) + "] (\"" + scene.objects[i].id + "\").parent",
                    "no other object has id \"" + parents[i] + "\"");
      }
      scene.objects[i].parent = p;
    }
    if (root.contains("agent_start")) {
      float xz[2];
      if (!read_vector(root["agent_start"], "agent_start (x, z)", 2, xz)) return false;
      scene.agent_start = Eigen::Vector2f(xz[0], xz[1]);
    }
    scene.compute_bounds();
    return true;
  }
};

std::string lower(std::string_view text) {
  std::string out(text);
  for (auto& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Known category of a lower-case, separator-free name, or "".
std::string known_category(const std::string& name) {
  static const std::map<std::string, std::string> kByLowerName = [] {
    std::map<std::string, std::string> names;
    for (std::string_view c : target_categories()) names[lower(c)] = std::string(c);
    for (std::string_view c : non_target_categories()) names[lower(c)] = std::string(c);
    for (const char* shell : {"floor", "wall", "ceiling", "structure"}) names.erase(shell);
    return names;
  }();
  const auto it = kByLowerName.find(name);
  return it == kByLowerName.end() ? std::string() : it->second;
}

// Splits a bare mesh into architecture and one object per node that names a
// category (the topmost such node above a part takes it; the root node, often
// named after the file, is never matched).
void add_split_model(Scene& scene, ImportedModel imported, const std::string& path) {
  const auto& nodes = imported.nodes;
  std::vector<std::string> category(nodes.size());
  for (std::size_t n = 0; n < nodes.size(); ++n) {
    if (nodes[n].parent >= 0) category[n] = category_from_node_name(nodes[n].name);
  }
  std::vector<int> owner(nodes.size(), -1);  // node -> topmost matched node above it, or -1
  for (std::size_t n = 0; n < nodes.size(); ++n) {
    const int parent = nodes[n].parent;  // parents come first (depth first)
    if (parent >= 0 && owner[parent] >= 0) {
      owner[n] = owner[parent];
    } else if (!category[n].empty()) {
      owner[n] = static_cast<int>(n);
    }
  }
  const int texture_offset = static_cast<int>(scene.textures.size());
  const int material_offset = static_cast<int>(scene.materials.size());
  for (auto& texture : imported.textures) scene.textures.push_back(std::move(texture));
  for (auto& material : imported.materials) {
    if (material.texture >= 0) material.texture += texture_offset;
    scene.materials.push_back(std::move(material));
  }
  Model architecture;
  architecture.source = path;
  std::map<int, Model> objects;  // by owner node, so in depth-first order
  for (std::size_t p = 0; p < imported.model.parts.size(); ++p) {
    MeshPart& part = imported.model.parts[p];
    if (part.material >= 0) part.material += material_offset;
    const int node = owner[imported.part_nodes[p]];
    Model& model = node < 0 ? architecture : objects[node];
    for (const auto& v : part.positions) model.bounds.extend(v);
    model.parts.push_back(std::move(part));
  }
  if (!architecture.parts.empty()) {
    scene.models.push_back(std::move(architecture));
    ArchitecturePiece piece;
    piece.model = static_cast<int>(scene.models.size()) - 1;
    scene.architecture.push_back(piece);
  }
  std::map<std::string, int> per_category;
  for (auto& [node, model] : objects) {
    model.source = path;
    scene.models.push_back(std::move(model));
    SceneObject object;
    object.category = category[node];
    object.id = object.category + "_" + std::to_string(per_category[object.category]++);
    object.model = static_cast<int>(scene.models.size()) - 1;
    object.is_static = true;
    scene.objects.push_back(std::move(object));
  }
}

std::string lower_extension(const fs::path& p) {
  std::string e = p.extension().string();
  for (auto& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

}  // namespace

std::string category_from_node_name(std::string_view name) {
  std::vector<std::string> words;
  std::string word;
  auto end_word = [&] {
    while (!word.empty() && std::isdigit(static_cast<unsigned char>(word.back()))) word.pop_back();
    if (!word.empty()) words.push_back(lower(word));
    word.clear();
  };
  for (const char c : name) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      word += c;
    } else {
      end_word();
    }
  }
  end_word();
  // The longest run of leading words (from `first`) that is a category.
  auto leading = [&](std::size_t first) -> std::string {
    for (std::size_t n = std::min<std::size_t>(words.size(), first + 4); n > first; --n) {
      std::string joined;
      for (std::size_t k = first; k < n; ++k) joined += words[k];
      if (std::string found = known_category(joined); !found.empty()) return found;
    }
    return {};
  };
  if (words.empty()) return {};
  if (words[0].size() > 3 && words[0].rfind("ifc", 0) == 0) {
    if (std::string found = leading(1); !found.empty()) return found;
    return known_category(words[0].substr(3));
  }
  return leading(0);
}

bool is_scene_description(const std::string& path) {
  return fs::is_directory(path) || lower_extension(path) == ".json";
}

Expected<Scene> parse_scene_json(const std::string& json_text, const std::string& file_name,
                                 const std::string& base_dir, bool decode_textures) {
  auto parsed = parse_json_checked(json_text, file_name);
  if (!parsed) return parsed.error();
  const json& root = *parsed;
  {
    // Every mesh file of the scene through import_mesh's isolated check in
    // one process first (precheck_meshes, mesh_import.h), not one per mesh.
    std::vector<std::string> meshes;
    for (const char* list : {"architecture", "objects"}) {
      if (!root.is_object() || !root.contains(list) || !root[list].is_array()) continue;
      for (const json& entry : root[list]) {
        if (!entry.is_object() || !entry.contains("mesh") || !entry["mesh"].is_string()) continue;
        const std::string mesh = entry["mesh"].get<std::string>();
        std::string archive, inner;
        if (split_archive_path(mesh, archive, inner)) continue;  // archives are not isolated
        meshes.push_back(fs::path(mesh).is_relative() ? (fs::path(base_dir) / mesh).string()
                                                      : mesh);
      }
    }
    precheck_meshes(meshes);
  }
  Parser parser;
  parser.file = file_name;
  parser.base_dir = base_dir;
  parser.decode_textures = decode_textures;
  try {
    parser.parse(root);
  } catch (const json::exception& e) {
    parser.fail("structure", e.what());
  }
  if (parser.error) return *parser.error;
  parser.scene.source = file_name;
  return std::move(parser.scene);
}

Expected<Scene> load_scene(const std::string& path, const SceneLoadOptions& options) {
  std::string archive, inner;
  const bool in_archive = split_archive_path(path, archive, inner);
  if (!in_archive && !fs::exists(path)) return make_error(path, "no such file or folder");
  if (!in_archive && is_scene_description(path)) {
    if (options.objects_from_nodes) {
      return make_error(path,
                        "objects from node names are for bare mesh files only; a scene folder "
                        "or scene.json lists its own objects");
    }
    const fs::path file = fs::is_directory(path) ? fs::path(path) / "scene.json" : fs::path(path);
    if (!fs::exists(file)) return make_error(file.string(), "no scene.json in this folder");
    std::ifstream in(file, std::ios::binary);
    if (!in) return make_error(file.string(), "cannot be read: " + describe_errno(errno));
    std::stringstream text;
    text << in.rdbuf();
    return parse_scene_json(text.str(), file.string(), file.parent_path().string(),
                            options.decode_textures);
  }
  ImportOptions import_options;
  import_options.up = options.up;
  import_options.unit_scale = options.unit_scale;
  import_options.decode_textures = options.decode_textures;
  auto imported = import_mesh(path, import_options);
  if (!imported) return imported.error();
  Scene scene;
  scene.name = fs::path(path).stem().string();
  scene.source = path;
  if (options.objects_from_nodes) {
    add_split_model(scene, std::move(imported).value(), path);
  } else {
    ArchitecturePiece piece;
    piece.model = add_model(scene, std::move(imported->model), std::move(imported->materials),
                            std::move(imported->textures));
    scene.architecture.push_back(piece);
  }
  scene.from_bare_mesh = true;
  scene.compute_bounds();
  return scene;
}

}  // namespace datnav
