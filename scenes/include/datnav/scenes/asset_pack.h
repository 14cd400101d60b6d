// Asset packs: the models the room generator furnishes rooms with.
//
// An asset is asked for by a *kind* ("KitchenSink", "Counter", "Toaster", ...),
// which fixes its datnav category ("Sink", "Counter", "Toaster") and its role
// in a layout. Two packs:
//  - builtin: primitive boxes and cylinders for every kind (always available,
//    fast; used for unit tests and when sweethome3d-furniture is absent);
//  - sh3d: real models from the Debian package sweethome3d-furniture, read out
//    of the .sh3f archives, resized to their catalogue size (cm -> m), pivot at
//    the base, textures kept (resized to at most kMaxTextureSide pixels a
//    side), and simplified with
//    meshoptimizer to a per-kind triangle budget. Kinds the catalogue has no
//    model for fall back to the builtin model (the asset's source says so).
// Every asset's model frame: metres, y-up, pivot at the base centre, front
// facing +z, width along x and depth along z.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "datnav/assets/mesh_import.h"
#include "datnav/base/expected.h"

namespace datnav::scenes {

struct AssetKind {
  std::string_view name;      // e.g. "KitchenSink"
  std::string_view category;  // datnav category, e.g. "Sink"
  int triangle_budget;        // at most this many triangles after simplification
};

// Every kind the generator uses, sorted by name.
const std::vector<AssetKind>& asset_kinds();
// The kind called `name`, or nullptr.
const AssetKind* find_asset_kind(std::string_view name);

struct Asset {
  std::string kind;
  std::string category;
  ImportedModel geometry;  // model frame as described above
  std::string source;  // "sweethome3d-furniture: Scopia.sh3f #395 Toaster" or "datnav builtin: ..."
  std::string license;  // "CC-BY 3.0 ... (creator)" or "CC0-1.0"
  Eigen::Vector3f size() const { return geometry.model.bounds.sizes(); }
  std::size_t triangles() const { return geometry.model.triangle_count(); }
};

class AssetPack {
 public:
  virtual ~AssetPack() = default;
  virtual std::string name() const = 0;  // "builtin" or "sh3d"
  // Number of variants of a kind (>= 1 for every kind of asset_kinds()).
  virtual int variants(std::string_view kind) const = 0;
  // Variant `variant % variants(kind)` of a kind; loaded on first use and kept.
  // Safe to call from several threads. Fails naming the archive when a model
  // cannot be read.
  virtual Expected<const Asset*> get(std::string_view kind, int variant) = 0;
};

// Primitive models for every kind.
std::unique_ptr<AssetPack> make_builtin_pack();

// Sweet Home 3D models from the .sh3f archives of `folder`. Fails when the
// folder holds no archive or an archive's catalogue cannot be read.
Expected<std::unique_ptr<AssetPack>> make_sh3d_pack(const std::string& folder);

// Longest side, in pixels, of a texture the sh3d pack keeps. A 300 x 300 view
// with a 90 degree field of view shows a 0.6 m wide cabinet front from 1 m as
// about 90 pixels, and the largest furniture close up as 300: 256 texels keep
// every pattern those views can show, and make a texture a few tens of KB in a
// GLB (most of the catalogue's textures are 128 to 512 pixels, a few up to
// 2048).
inline constexpr int kMaxTextureSide = 256;

// Resizes `texture` (area averaging, aspect kept) so that its longest side is
// at most `max_side` pixels; smaller textures are left as they are.
void fit_texture(Texture& texture, int max_side);
// fit_texture() on every texture of `m`.
void fit_textures(ImportedModel& m, int max_side);
// Folds every texture of `m` into its material's colour (base colour times the
// texture's mean), then drops the textures and uvs: the untextured look.
void fold_textures(ImportedModel& m);

// Simplifies every part of `model` with meshoptimizer so that the whole model
// has at most about `max_triangles` triangles (borders kept where possible,
// sloppy simplification when that is not enough). Bounds are recomputed.
void simplify_model(Model& model, std::size_t max_triangles);

}  // namespace datnav::scenes
