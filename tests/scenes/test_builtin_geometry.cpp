#include "builtin_geometry.h"

#include <gtest/gtest.h>

#include <set>

#include "datnav/scenes/asset_pack.h"

namespace datnav::scenes {
namespace {

// Every kind the generator uses has a builtin model of its own (the table
// leaves none to the fallback box), standing on y = 0, centred in x and z,
// named after its kind, and its two variants differ.
TEST(BuiltinGeometry, EveryKindHasItsOwnModelOnItsBase) {
  std::set<std::size_t> triangle_counts;
  for (const AssetKind& kind : asset_kinds()) {
    const ImportedModel a = builtin_geometry(kind.name, 0);
    const ImportedModel b = builtin_geometry(kind.name, 1);
    EXPECT_EQ(a.model.source, "builtin:" + std::string(kind.name));
    ASSERT_FALSE(a.model.parts.empty()) << kind.name;
    EXPECT_FALSE(a.materials.empty()) << kind.name;
    EXPECT_NEAR(a.model.bounds.min().y(), 0.0f, 1e-6f) << kind.name;
    EXPECT_NEAR(a.model.bounds.center().x(), 0.0f, 1e-5f) << kind.name;
    EXPECT_NEAR(a.model.bounds.center().z(), 0.0f, 1e-5f) << kind.name;
    EXPECT_GT(a.model.bounds.sizes().minCoeff(), 0.0f) << kind.name;
    std::size_t triangles = 0;
    for (const auto& part : a.model.parts) triangles += part.indices.size() / 3;
    triangle_counts.insert(triangles);
    // The fallback is a single 0.2 m box (12 triangles); no kind uses it.
    const bool fallback = a.model.parts.size() == 1 && triangles == 12 &&
                          a.model.bounds.sizes().isApprox(Eigen::Vector3f(0.2f, 0.2f, 0.2f));
    EXPECT_FALSE(fallback) << kind.name;
    bool differ = a.model.bounds.sizes() != b.model.bounds.sizes();
    for (std::size_t m = 0; m < std::min(a.materials.size(), b.materials.size()); ++m)
      differ = differ || a.materials[m].base_color != b.materials[m].base_color;
    // Kinds whose variants share shape and colour (a plate is a plate).
    const std::set<std::string_view> same = {
        "Cooktop",       "KitchenSink", "Plate",       "CellPhone",  "LightSwitch", "SmallPlant",
        "RemoteControl", "FloorLamp",   "FloorPlant",  "NightStand", "Toilet",      "BathroomSink",
        "ShowerStall",   "TowelRack",   "ToiletPaper", "Mirror",     "Stool",       "ArmChair"};
    if (!same.count(kind.name)) {
      EXPECT_TRUE(differ) << kind.name;
    }
  }
  EXPECT_GT(triangle_counts.size(), 10u);  // the kinds are different models
}

// Worked by hand: the fridge is a 0.7 x 1.7 x 0.68 m box (1.85 m tall in
// variant 1) with a 4 cm handle standing 2 cm proud of its front.
TEST(BuiltinGeometry, TheFridgeByHand) {
  const ImportedModel f = builtin_geometry("Fridge", 0);
  EXPECT_NEAR(f.model.bounds.sizes().x(), 0.7f, 1e-6f);
  EXPECT_NEAR(f.model.bounds.sizes().y(), 1.7f, 1e-6f);
  EXPECT_NEAR(f.model.bounds.sizes().z(), 0.36f + 0.02f + 0.34f, 1e-6f);
  EXPECT_EQ(f.model.parts.size(), 2u);
  EXPECT_NEAR(builtin_geometry("Fridge", 1).model.bounds.sizes().y(), 1.85f, 1e-6f);
}

}  // namespace
}  // namespace datnav::scenes
