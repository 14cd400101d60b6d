#include "datnav/scenes/asset_pack.h"

#include <meshoptimizer.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <numeric>

#include "builtin_geometry.h"
#include "datnav/scenes/sh3d_catalog.h"

namespace datnav::scenes {
namespace {

namespace fs = std::filesystem;

// name, category, triangle budget (a few hundred for small objects, under 2k
// for the largest furniture, so that a room stays under 15k).
const std::vector<AssetKind> kKinds = [] {
  std::vector<AssetKind> k = {{"AlarmClock", "AlarmClock", 400},
                              {"Apple", "Apple", 200},
                              {"ArmChair", "ArmChair", 900},
                              {"BaseballBat", "BaseballBat", 200},
                              {"BasketBall", "BasketBall", 300},
                              {"Bathtub", "Bathtub", 900},
                              {"BathroomSink", "Sink", 900},
                              {"Bed", "Bed", 1500},
                              {"Book", "Book", 120},
                              {"Bottle", "Bottle", 120},
                              {"Bowl", "Bowl", 200},
                              {"CellPhone", "CellPhone", 100},
                              {"Chair", "Chair", 500},
                              {"CoffeeMachine", "CoffeeMachine", 400},
                              {"CoffeeTable", "CoffeeTable", 500},
                              {"Cooktop", "StoveBurner", 300},
                              {"Counter", "Counter", 250},
                              {"Desk", "Desk", 700},
                              {"DeskLamp", "DeskLamp", 350},
                              {"DiningTable", "DiningTable", 600},
                              {"Door", "Door", 100},
                              {"Dresser", "Dresser", 700},
                              {"FloorLamp", "FloorLamp", 500},
                              {"FloorPlant", "HousePlant", 700},
                              {"Fridge", "Fridge", 1000},
                              {"GarbageCan", "GarbageCan", 300},
                              {"Kettle", "Kettle", 300},
                              {"KitchenSink", "Sink", 1000},
                              {"Laptop", "Laptop", 450},
                              {"LightSwitch", "LightSwitch", 60},
                              {"Microwave", "Microwave", 300},
                              {"Mirror", "Mirror", 40},
                              {"Mug", "Mug", 150},
                              {"NightStand", "NightStand", 400},
                              {"Painting", "Painting", 40},
                              {"Pan", "Pan", 200},
                              {"Plate", "Plate", 100},
                              {"Pot", "Pot", 300},
                              {"RemoteControl", "RemoteControl", 120},
                              {"Rug", "Rug", 60},
                              {"Shelf", "Shelf", 700},
                              {"ShowerStall", "ShowerStall", 800},
                              {"SmallPlant", "HousePlant", 300},
                              {"Sofa", "Sofa", 1500},
                              {"SprayBottle", "SprayBottle", 250},
                              {"Stool", "Stool", 400},
                              {"TVStand", "TVStand", 500},
                              {"Television", "Television", 400},
                              {"Toaster", "Toaster", 550},
                              {"Toilet", "Toilet", 900},
                              {"ToiletPaper", "ToiletPaper", 150},
                              {"TowelRack", "TowelRack", 200},
                              {"Vase", "Vase", 300},
                              {"Window", "Window", 100}};
  std::sort(k.begin(), k.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  return k;
}();

// ---------------------------------------------------------------- builtin --

class BuiltinPack : public AssetPack {
 public:
  std::string name() const override { return "builtin"; }
  int variants(std::string_view) const override { return 2; }
  Expected<const Asset*> get(std::string_view kind, int variant) override {
    const AssetKind* k = find_asset_kind(kind);
    if (!k) return make_error(std::string(kind), "unknown asset kind");
    variant = ((variant % 2) + 2) % 2;
    std::lock_guard lock(mutex_);
    auto& slot = cache_[{std::string(kind), variant}];
    if (!slot) {
      slot = std::make_unique<Asset>();
      slot->kind = kind;
      slot->category = k->category;
      slot->geometry = builtin_geometry(kind, variant);
      slot->source =
          "datnav builtin primitive " + std::string(kind) + " v" + std::to_string(variant);
      slot->license = "CC0-1.0";
    }
    return static_cast<const Asset*>(slot.get());
  }

 private:
  std::mutex mutex_;
  std::map<std::pair<std::string, int>, std::unique_ptr<Asset>> cache_;
};

// ------------------------------------------------------------------- sh3d --

// Catalogue names (exact, any archive) that stand for a kind, with size
// limits in cm (0 = none) that keep odd entries out.
struct Sh3dRule {
  std::string_view kind;
  std::vector<std::string_view> names;
  float min_height = 0, max_height = 0, max_width = 0;
};

const std::vector<Sh3dRule> kSh3dRules = {
    {"AlarmClock", {"Clock"}, 0, 20, 0},
    // No Apple: the catalogue's "Apples" (Scopia) is a 26 cm heap of several;
    // no BaseballBat ("Table tennis bat" is a paddle): both use the builtin model.
    {"ArmChair", {"Armchair"}, 0, 110, 110},
    {"Bathtub", {"Bath"}},
    {"BathroomSink", {"Washbasin"}, 80, 100, 0},
    {"BasketBall", {"Basketball"}},
    {"Bed", {"Bed"}, 0, 0, 210},
    {"Book", {"Book"}},
    {"Bottle", {"Milk", "Beer bottle", "Yogurt bottle"}},
    {"Bowl", {"Bowl"}},
    {"CellPhone", {"Mobile phone", "Apple iPhone"}},
    {"Chair", {"Chair", "Oak chair", "Chair with cushion", "Osaka chair"}, 0, 110, 60},
    {"CoffeeMachine", {"Coffee maker", "Coffee brewer", "Coffee machine"}},
    {"CoffeeTable", {"Coffee table"}, 0, 0, 130},
    {"Cooktop", {"Cooktop", "Induction cooker 4 zones"}},
    {"Counter", {"Lower cabinet", "Drawers cabinet", "Small lower cabinet"}},
    {"Desk", {"Desk", "Wooden desk", "Desk table"}, 0, 80, 165},
    {"DeskLamp", {"Desk lamp"}},
    {"DiningTable", {"Table with tablecloth", "Round table", "Oak table"}, 0, 0, 125},
    {"Dresser", {"Dresser with drawers", "Chest"}},
    {"FloorLamp", {"Lamp"}, 120, 0, 0},
    {"FloorPlant", {"Plant", "Decorative plant", "Indoor plant"}, 30, 0, 90},
    {"Fridge", {"Fridge", "Refrigerator", "Large fridge"}},
    {"GarbageCan", {"Dustbin", "Recycling bin", "Bullet trash can"}},
    {"Kettle", {"Espresso kettle", "Teapot"}},
    {"KitchenSink", {"Sink cabinet", "Sink"}},
    {"Laptop", {"Laptop", "Apple iBook"}},
    {"LightSwitch", {"Wall switch", "Square switch", "Rounded switch"}},
    {"Microwave", {"Microwave"}},
    {"Mug", {"Coffee mug", "Coffee cup"}},
    {"NightStand", {"Bedside table"}},
    {"Plate", {"Plate", "Oval plate"}},
    {"Pot", {"Large pan"}},
    {"RemoteControl", {"TV remote control"}},
    {"Rug", {"Oriental rug", "Round carpet"}},
    {"Shelf", {"Shelves", "Bookcase"}, 0, 190, 170},
    {"ShowerStall", {"Shower stall"}},
    {"SmallPlant", {"Little plant", "Cactus", "Succulent plant"}},
    {"Sofa", {"Sofa", "Couch", "Sofa 2 seats"}, 0, 0, 230},
    {"SprayBottle", {"Spray bottle"}},
    {"Stool", {"Stool"}},
    {"TVStand", {"TV stand"}},
    {"Television", {"TV", "TV 16:9"}},
    {"Toaster", {"Toaster"}},
    {"Toilet", {"Toilets unit"}},
    {"ToiletPaper", {"Toilet paper dispenser"}},
    {"TowelRack", {"Towel rack"}, 20, 0, 0},
    {"Vase", {"Vase"}, 0, 55, 0},  // table vases (30-51 cm), not the 87 cm one with flowers
};

// The mean colour of a texture times a material's colour (opaque).
Eigen::Vector4f folded_colour(const Material& material, const Texture& t) {
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  const std::size_t n = t.rgba.size() / 4;
  for (std::size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 4; ++c) sum[c] += t.rgba[4 * i + c];
  }
  if (n == 0) return material.base_color;
  Eigen::Vector4f colour =
      material.base_color.cwiseProduct((sum / (255.0 * static_cast<double>(n))).cast<float>());
  colour[3] = 1.0f;
  return colour;
}

// Parts without uvs cannot show their material's texture: they get a copy of
// the material with the texture folded into its colour (what they looked like
// before textures were kept), instead of the bare base colour.
void fold_textures_of_parts_without_uvs(ImportedModel& m) {
  std::map<int, int> folded;  // textured material -> its folded copy
  for (auto& part : m.model.parts) {
    if (part.material < 0 || !part.uvs.empty()) continue;
    const Material& material = m.materials[static_cast<std::size_t>(part.material)];
    if (material.texture < 0 || material.texture >= static_cast<int>(m.textures.size())) continue;
    auto [it, inserted] = folded.emplace(part.material, static_cast<int>(m.materials.size()));
    if (inserted) {
      Material copy = material;
      copy.base_color = folded_colour(material, m.textures[material.texture]);
      copy.texture = -1;
      m.materials.push_back(copy);
    }
    part.material = it->second;
  }
}

class Sh3dPack : public AssetPack {
 public:
  explicit Sh3dPack(std::vector<CatalogEntry> entries) : entries_(std::move(entries)) {
    for (const auto& rule : kSh3dRules) {
      auto& list = variants_[std::string(rule.kind)];
      for (std::size_t i = 0; i < entries_.size(); ++i) {
        const CatalogEntry& e = entries_[i];
        if (std::find(rule.names.begin(), rule.names.end(), e.name) == rule.names.end()) continue;
        if (rule.min_height > 0 && e.height_cm < rule.min_height) continue;
        if (rule.max_height > 0 && e.height_cm > rule.max_height) continue;
        if (rule.max_width > 0 && std::max(e.width_cm, e.depth_cm) > rule.max_width) continue;
        list.push_back(i);
      }
    }
  }
  std::string name() const override { return "sh3d"; }
  int variants(std::string_view kind) const override {
    const auto it = variants_.find(std::string(kind));
    return it == variants_.end() || it->second.empty() ? builtin_.variants(kind)
                                                       : static_cast<int>(it->second.size());
  }
  // Variant `variant` of a kind, or the next one whose simplified model keeps
  // within 1.5 x the kind's triangle budget (the smallest when none does; the
  // builtin model when even that one needs more than 3 x the budget).
  Expected<const Asset*> get(std::string_view kind, int variant) override {
    const AssetKind* k = find_asset_kind(kind);
    if (!k) return make_error(std::string(kind), "unknown asset kind");
    const auto it = variants_.find(std::string(kind));
    if (it == variants_.end() || it->second.empty()) return builtin_.get(kind, variant);
    const int n = static_cast<int>(it->second.size());
    variant = ((variant % n) + n) % n;
    std::lock_guard lock(mutex_);
    const Asset* best = nullptr;
    for (int step = 0; step < n; ++step) {
      auto a = load(*k, it->second[(variant + step) % n]);
      if (!a) return a.error();
      if (!best || (*a)->triangles() < best->triangles()) best = *a;
      if ((*a)->triangles() * 2 <= static_cast<std::size_t>(k->triangle_budget) * 3) return *a;
    }
    if (best->triangles() > static_cast<std::size_t>(k->triangle_budget) * 3)
      return builtin_.get(kind, variant);
    return best;
  }

 private:
  Expected<const Asset*> load(const AssetKind& k, std::size_t entry) {
    auto& slot = cache_[{std::string(k.name), static_cast<int>(entry)}];
    if (!slot) {
      const CatalogEntry& e = entries_[entry];
      auto imported = import_mesh(e.mesh_path(), e.import_options());
      if (!imported) return imported.error();
      auto asset = std::make_unique<Asset>();
      asset->kind = k.name;
      asset->category = k.category;
      asset->geometry = std::move(imported.value());
      fit_textures(asset->geometry, kMaxTextureSide);
      fold_textures_of_parts_without_uvs(asset->geometry);
      simplify_model(asset->geometry.model, static_cast<std::size_t>(k.triangle_budget));
      pivot_to_base(asset->geometry.model);
      asset->source = "sweethome3d-furniture " + fs::path(e.archive).filename().string() + " #" +
                      std::to_string(e.number) + " \"" + e.name + "\"" +
                      (e.creator.empty() ? "" : " by " + e.creator);
      asset->license = e.license;
      slot = std::move(asset);
    }
    return static_cast<const Asset*>(slot.get());
  }

  std::vector<CatalogEntry> entries_;
  std::map<std::string, std::vector<std::size_t>> variants_;
  BuiltinPack builtin_;
  std::mutex mutex_;
  std::map<std::pair<std::string, int>, std::unique_ptr<Asset>> cache_;
};

}  // namespace

const std::vector<AssetKind>& asset_kinds() { return kKinds; }

const AssetKind* find_asset_kind(std::string_view name) {
  const auto it =
      std::lower_bound(kKinds.begin(), kKinds.end(), name,
                       [](const AssetKind& k, std::string_view n) { return k.name < n; });
  return it != kKinds.end() && it->name == name ? &*it : nullptr;
}

void fold_textures(ImportedModel& m) {
  for (auto& material : m.materials) {
    if (material.texture < 0 || material.texture >= static_cast<int>(m.textures.size())) continue;
    material.base_color = folded_colour(material, m.textures[material.texture]);
    material.texture = -1;
  }
  m.textures.clear();
  for (auto& part : m.model.parts) part.uvs.clear();
}

void fit_texture(Texture& texture, int max_side) {
  const int longest = std::max(texture.width, texture.height);
  if (longest <= max_side || texture.width <= 0 || texture.height <= 0) return;
  const double scale = static_cast<double>(max_side) / longest;
  const int w = std::max(1, static_cast<int>(std::lround(texture.width * scale)));
  const int h = std::max(1, static_cast<int>(std::lround(texture.height * scale)));
  const cv::Mat source(texture.height, texture.width, CV_8UC4, texture.rgba.data());
  cv::Mat resized;
  // Area averaging: each texel is the mean of the source texels it covers, so
  // fine patterns become their local colour instead of aliasing.
  cv::resize(source, resized, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  texture.width = w;
  texture.height = h;
  texture.rgba.assign(resized.data, resized.data + resized.total() * resized.elemSize());
}

void fit_textures(ImportedModel& m, int max_side) {
  for (auto& texture : m.textures) fit_texture(texture, max_side);
}

std::unique_ptr<AssetPack> make_builtin_pack() { return std::make_unique<BuiltinPack>(); }

Expected<std::unique_ptr<AssetPack>> make_sh3d_pack(const std::string& folder) {
  const auto archives = sh3d_archives(folder);
  if (archives.empty()) {
    return make_error(folder,
                      "no Sweet Home 3D furniture archives (.sh3f) found "
                      "(install the Debian package sweethome3d-furniture)");
  }
  std::vector<CatalogEntry> entries;
  for (const auto& archive : archives) {
    auto catalog = read_sh3d_catalog(archive);
    if (!catalog) return catalog.error();
    for (auto& e : *catalog) entries.push_back(std::move(e));
  }
  return std::unique_ptr<AssetPack>(std::make_unique<Sh3dPack>(std::move(entries)));
}

namespace {

Eigen::AlignedBox3f index_bounds(const std::vector<Eigen::Vector3f>& positions,
                                 const std::vector<std::uint32_t>& indices, std::size_t count) {
  Eigen::AlignedBox3f b;
  for (std::size_t i = 0; i < count; ++i) b.extend(positions[indices[i]]);
  return b;
}

// Drops triangles of (near) zero area.
std::size_t drop_degenerate(const std::vector<Eigen::Vector3f>& positions,
                            std::vector<std::uint32_t>& indices, std::size_t count) {
  std::size_t out = 0;
  for (std::size_t t = 0; t + 2 < count; t += 3) {
    const auto &a = positions[indices[t]], &b = positions[indices[t + 1]],
               &c = positions[indices[t + 2]];
    if ((b - a).cross(c - a).norm() <= 1e-12f) continue;
    for (int k = 0; k < 3; ++k) indices[out++] = indices[t + k];
  }
  return out;
}

// Simplified index list of one part, at most about `target` indices where
// that keeps the part's silhouette: its bounds may shrink by at most 5%.
std::vector<std::uint32_t> simplify_part(const MeshPart& part, std::size_t target) {
  const std::size_t count = part.indices.size();
  const std::size_t vertices = part.positions.size();
  constexpr std::size_t stride = sizeof(Eigen::Vector3f);
  const float* xyz = part.positions.front().data();
  // Weld by position only, so that normal seams do not lock edges; a textured
  // part is welded by position and uv, so that the simplified triangles keep
  // their own texture coordinates (uv seams stay borders).
  std::vector<std::uint32_t> shadow(count);
  if (part.uvs.size() == vertices) {
    std::vector<float> keys;
    keys.reserve(vertices * 5);
    for (std::size_t v = 0; v < vertices; ++v) {
      keys.insert(keys.end(), {part.positions[v].x(), part.positions[v].y(), part.positions[v].z(),
                               part.uvs[v].x(), part.uvs[v].y()});
    }
    meshopt_generateShadowIndexBuffer(shadow.data(), part.indices.data(), count, keys.data(),
                                      vertices, 5 * sizeof(float), 5 * sizeof(float));
  } else {
    meshopt_generateShadowIndexBuffer(shadow.data(), part.indices.data(), count, xyz, vertices,
                                      stride, stride);
  }
  const Eigen::AlignedBox3f before = index_bounds(part.positions, part.indices, count);
  const auto keeps_shape = [&](const std::vector<std::uint32_t>& idx, std::size_t n) {
    if (n == 0) return false;
    const Eigen::Vector3f a = before.sizes(), b = index_bounds(part.positions, idx, n).sizes();
    for (int k = 0; k < 3; ++k) {
      if (b[k] < 0.95f * a[k] - 1e-4f) return false;
    }
    return true;
  };
  std::vector<std::uint32_t> best = part.indices;
  std::vector<std::uint32_t> out(count);
  for (const float error : {0.01f, 0.05f, 0.15f}) {
    std::size_t n =
        meshopt_simplify(out.data(), shadow.data(), count, xyz, vertices, stride, target, error);
    n = drop_degenerate(part.positions, out, n);
    if (keeps_shape(out, n) && n < best.size()) best.assign(out.begin(), out.begin() + n);
    if (best.size() <= target + target / 2) return best;
  }
  for (const float error : {0.005f, 0.01f, 0.02f, 0.04f, 0.08f}) {
    std::size_t n = meshopt_simplifySloppy(out.data(), shadow.data(), count, xyz, vertices, stride,
                                           target, error);
    n = drop_degenerate(part.positions, out, n);
    if (keeps_shape(out, n) && n < best.size()) best.assign(out.begin(), out.begin() + n);
    if (best.size() <= target + target / 2) break;
  }
  return best;
}

// Keeps only the vertices `indices` use, in first-use order.
void compact_part(MeshPart& part, std::vector<std::uint32_t> indices) {
  std::vector<std::uint32_t> remap(part.positions.size(), UINT32_MAX);
  MeshPart compact;
  compact.material = part.material;
  for (auto& index : indices) {
    if (remap[index] == UINT32_MAX) {
      remap[index] = static_cast<std::uint32_t>(compact.positions.size());
      compact.positions.push_back(part.positions[index]);
      compact.normals.push_back(part.normals[index]);
      if (!part.uvs.empty()) compact.uvs.push_back(part.uvs[index]);
    }
    index = remap[index];
  }
  compact.indices = std::move(indices);
  part = std::move(compact);
}

}  // namespace

void simplify_model(Model& model, std::size_t max_triangles) {
  // Unused vertices would count in bounds and convex hulls: drop them first.
  for (auto& part : model.parts) compact_part(part, part.indices);
  const std::size_t total = model.triangle_count();
  if (total <= max_triangles || total == 0) {
    model.bounds.setEmpty();
    for (const auto& part : model.parts) {
      for (const auto& p : part.positions) model.bounds.extend(p);
    }
    return;
  }
  const double ratio = static_cast<double>(max_triangles) / static_cast<double>(total);
  for (auto& part : model.parts) {
    if (part.indices.empty()) continue;
    const std::size_t target =
        3 * std::max<std::size_t>(2, static_cast<std::size_t>(part.triangle_count() * ratio));
    std::vector<std::uint32_t> out = simplify_part(part, target);
    compact_part(part, std::move(out));
  }
  std::erase_if(model.parts, [](const MeshPart& p) { return p.indices.empty(); });
  model.bounds.setEmpty();
  for (const auto& part : model.parts) {
    for (const auto& p : part.positions) model.bounds.extend(p);
  }
}

}  // namespace datnav::scenes
