#include "datnav/scenes/asset_pack.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "../sim/test_files.h"
#include "datnav/scenes/sh3d_catalog.h"
#include "datnav/sim/categories.h"

namespace datnav::scenes {
namespace {

bool have_sh3d() { return !sh3d_archives().empty(); }

void expect_valid(const Asset& a, const AssetKind& kind) {
  SCOPED_TRACE(a.source);
  EXPECT_EQ(a.category, kind.category);
  EXPECT_GT(a.triangles(), 0u);
  EXPECT_LE(a.triangles(), static_cast<std::size_t>(kind.triangle_budget) * 3);
  const Eigen::AlignedBox3f& b = a.geometry.model.bounds;
  // Pivot at the base centre.
  EXPECT_NEAR(b.min().y(), 0.0f, 1e-4f);
  EXPECT_NEAR(b.center().x(), 0.0f, 1e-3f);
  EXPECT_NEAR(b.center().z(), 0.0f, 1e-3f);
  EXPECT_GT(b.sizes().minCoeff(), 0.0f);
  EXPECT_LT(b.sizes().maxCoeff(), 3.0f);
  EXPECT_FALSE(a.source.empty());
  EXPECT_FALSE(a.license.empty());
  for (const auto& part : a.geometry.model.parts) {
    EXPECT_EQ(part.positions.size(), part.normals.size());
    for (auto index : part.indices) ASSERT_LT(index, part.positions.size());
  }
}

TEST(AssetKinds, SortedAndKnownCategories) {
  const auto& kinds = asset_kinds();
  ASSERT_GT(kinds.size(), 40u);
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    EXPECT_TRUE(is_known_category(kinds[i].category)) << kinds[i].category;
    if (i > 0) {
      EXPECT_LT(kinds[i - 1].name, kinds[i].name);
    }
    EXPECT_EQ(find_asset_kind(kinds[i].name), &kinds[i]);
  }
  EXPECT_EQ(find_asset_kind("Spaceship"), nullptr);
  // Every one of the 22 targets has a kind.
  for (auto target : target_categories()) {
    bool found = false;
    for (const auto& k : kinds) found = found || k.category == target;
    EXPECT_TRUE(found) << target;
  }
}

TEST(BuiltinPack, EveryKindAndVariant) {
  auto pack = make_builtin_pack();
  EXPECT_EQ(pack->name(), "builtin");
  for (const auto& kind : asset_kinds()) {
    ASSERT_GE(pack->variants(kind.name), 1);
    for (int v = 0; v < pack->variants(kind.name); ++v) {
      auto a = pack->get(kind.name, v);
      ASSERT_TRUE(a) << a.error().message;
      expect_valid(**a, kind);
    }
  }
  // Cached: the same pointer twice; unknown kinds fail by name.
  EXPECT_EQ(*pack->get("Toaster", 0), *pack->get("Toaster", 2));
  auto bad = pack->get("Spaceship", 0);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("Spaceship"), std::string::npos);
}

TEST(BuiltinPack, RealisticSizes) {
  auto pack = make_builtin_pack();
  EXPECT_NEAR((*pack->get("Counter", 0))->size().y(), 0.9f, 0.01f);
  EXPECT_NEAR((*pack->get("Fridge", 0))->size().y(), 1.7f, 0.01f);
  EXPECT_LT((*pack->get("CellPhone", 0))->size().maxCoeff(), 0.2f);
}

TEST(Simplify, ReachesBudgetAndKeepsBounds) {
  // A finely tessellated sphere-ish blob: 48 x 24 quads.
  Model m;
  MeshPart p;
  p.material = 0;
  const int nu = 48, nv = 24;
  for (int j = 0; j <= nv; ++j) {
    for (int i = 0; i <= nu; ++i) {
      const float u = 2 * float(M_PI) * i / nu, v = float(M_PI) * j / nv;
      const Eigen::Vector3f n(std::sin(v) * std::cos(u), std::cos(v), std::sin(v) * std::sin(u));
      p.positions.push_back(n * 0.5f);
      p.normals.push_back(n);
    }
  }
  for (int j = 0; j < nv; ++j) {
    for (int i = 0; i < nu; ++i) {
      const std::uint32_t a = j * (nu + 1) + i, b = a + 1, c = a + nu + 1, d = c + 1;
      p.indices.insert(p.indices.end(), {a, c, b, b, c, d});
    }
  }
  m.parts.push_back(p);
  for (const auto& q : p.positions) m.bounds.extend(q);
  ASSERT_EQ(m.triangle_count(), 2u * nu * nv);
  simplify_model(m, 300);
  EXPECT_LE(m.triangle_count(), 450u);
  EXPECT_GT(m.triangle_count(), 50u);
  EXPECT_NEAR(m.bounds.sizes().x(), 1.0f, 0.1f);
  EXPECT_NEAR(m.bounds.sizes().y(), 1.0f, 0.1f);
  for (auto index : m.parts[0].indices) ASSERT_LT(index, m.parts[0].positions.size());
}

TEST(Sh3dPack, MissingFolderFailsByName) {
  auto pack = make_sh3d_pack("/nonexistent/furniture");
  ASSERT_FALSE(pack);
  EXPECT_NE(pack.error().message.find("/nonexistent/furniture"), std::string::npos);
  EXPECT_NE(pack.error().message.find("sweethome3d-furniture"), std::string::npos);
}

TEST(Sh3dPack, CorruptArchiveFailsByName) {
  const auto dir = testing::temp_folder();
  { std::ofstream(dir / "Broken.sh3f") << "this is not a zip"; }
  auto pack = make_sh3d_pack(dir.string());
  ASSERT_FALSE(pack);
  EXPECT_NE(pack.error().message.find("Broken.sh3f"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(Sh3dPack, EveryKindLoadsWithinBudget) {
  if (!have_sh3d()) GTEST_SKIP() << "sweethome3d-furniture is not installed";
  auto made = make_sh3d_pack(kSh3dFurnitureDir);
  ASSERT_TRUE(made) << made.error().message;
  auto& pack = **made;
  EXPECT_EQ(pack.name(), "sh3d");
  int real = 0, within = 0, total = 0;
  for (const auto& kind : asset_kinds()) {
    for (int v = 0; v < pack.variants(kind.name); ++v) {
      auto a = pack.get(kind.name, v);
      ASSERT_TRUE(a) << a.error().message;
      expect_valid(**a, kind);
      if ((*a)->source.find("sweethome3d") != std::string::npos) ++real;
      within += (*a)->triangles() * 2 <= static_cast<std::size_t>(kind.triangle_budget) * 3;
      ++total;
      std::cout << kind.name << " v" << v << ": " << (*a)->triangles() << " triangles, "
                << (*a)->size().transpose() << " m, " << (*a)->source << "\n";
    }
  }
  EXPECT_GT(real, 60);
  // At least 80% of the models keeps within 1.5 x its budget after simplification.
  EXPECT_GE(within * 10, total * 8) << within << " of " << total;
  // Real sizes from the catalogue (cm -> m): Blend Swap's microwave is
  // 40.2 wide, 24.75 high and 35.8 deep.
  auto microwave = pack.get("Microwave", 0);
  ASSERT_TRUE(microwave);
  EXPECT_NEAR((*microwave)->size().x(), 0.402f, 0.01f);
  EXPECT_NEAR((*microwave)->size().y(), 0.2475f, 0.01f);
  EXPECT_NEAR((*microwave)->size().z(), 0.358f, 0.01f);
  EXPECT_NE((*microwave)->source.find("BlendSwap-CC-BY.sh3f #48"), std::string::npos);
  EXPECT_NE((*microwave)->license.find("Creative Commons Attribution"), std::string::npos);
}

}  // namespace
}  // namespace datnav::scenes
