// Internal to datnav_scenes: the builtin asset pack's models, made from boxes,
// frusta and balls (no files), and the pivot every pack's models share.
#pragma once

#include <string_view>

#include "datnav/assets/mesh_import.h"
#include "datnav/assets/scene.h"

namespace datnav::scenes {

// The builtin model of an asset kind (asset_pack.h's kinds); variant 0 or 1
// changes proportions and colours. Pivoted to its base (pivot_to_base).
ImportedModel builtin_geometry(std::string_view kind, int variant);

// Moves a model so that its bounds sit on y = 0, centred in x and z.
void pivot_to_base(Model& model);

}  // namespace datnav::scenes
