#include "datnav/scenes/asset_pack.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "datnav/base/categories.h"
#include "datnav/scenes/sh3d_catalog.h"
#include "test_files.h"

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

// Every RoboTHOR target has a kind; the plants are HousePlants (AI2-THOR's
// name) and the new small objects have their real sizes.
TEST(BuiltinPack, RobothorTargetsHaveKindsOfRealSizes) {
  for (auto target : robothor_target_set().categories) {
    bool found = false;
    for (const auto& k : asset_kinds()) found = found || k.category == target;
    EXPECT_TRUE(found) << target;
  }
  EXPECT_EQ(find_asset_kind("FloorPlant")->category, "HousePlant");
  EXPECT_EQ(find_asset_kind("SmallPlant")->category, "HousePlant");
  auto pack = make_builtin_pack();
  struct Expect {
    const char* kind;
    float lo, hi;  // m, the largest side
  };
  for (const Expect& e : {Expect{"Apple", 0.06f, 0.11f}, Expect{"BasketBall", 0.22f, 0.26f},
                          Expect{"BaseballBat", 0.8f, 0.9f}, Expect{"SprayBottle", 0.2f, 0.32f},
                          Expect{"Vase", 0.2f, 0.55f}}) {
    for (int v = 0; v < 2; ++v) {
      auto a = pack->get(e.kind, v);
      ASSERT_TRUE(a) << a.error().message;
      const Eigen::Vector3f size = (*a)->size();
      EXPECT_GE(size.maxCoeff(), e.lo) << e.kind << " " << size.transpose();
      EXPECT_LE(size.maxCoeff(), e.hi) << e.kind << " " << size.transpose();
    }
  }
  // The bat stands upright (leaning back against a wall), the ball is round.
  const Eigen::Vector3f bat = (*pack->get("BaseballBat", 0))->size();
  EXPECT_GT(bat.y(), 3 * bat.z());
  const Eigen::Vector3f ball = (*pack->get("BasketBall", 0))->size();
  EXPECT_NEAR(ball.x(), ball.y(), 0.02f);
  EXPECT_NEAR(ball.z(), ball.y(), 0.02f);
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
  // RoboTHOR's new targets: the catalogue's basketball, spray bottle and vases
  // at their catalogue sizes; apple and baseball bat are builtin models.
  const auto real_model = [&](const char* kind, const char* name) {
    auto a = pack.get(kind, 0);
    EXPECT_TRUE(a) << kind;
    if (!a) return Eigen::Vector3f(0, 0, 0);
    EXPECT_NE((*a)->source.find(name), std::string::npos) << (*a)->source;
    return Eigen::Vector3f((*a)->size());
  };
  EXPECT_NEAR(real_model("BasketBall", "\"Basketball\"").y(), 0.238f, 0.01f);
  EXPECT_NEAR(real_model("SprayBottle", "\"Spray bottle\"").y(), 0.30f, 0.01f);
  for (int v = 0; v < pack.variants("Vase"); ++v) {
    auto vase = pack.get("Vase", v);
    ASSERT_TRUE(vase);
    EXPECT_NE((*vase)->source.find("\"Vase\""), std::string::npos) << (*vase)->source;
    EXPECT_LE((*vase)->size().y(), 0.55f);
  }
  for (const char* kind : {"Apple", "BaseballBat"}) {
    auto a = pack.get(kind, 0);
    ASSERT_TRUE(a);
    EXPECT_NE((*a)->source.find("datnav builtin"), std::string::npos) << (*a)->source;
  }
}

TEST(FitTexture, ShrinksToTheBudgetKeepingAspectAndColours) {
  // 1024 x 512: left half red, right half blue.
  Texture t;
  t.width = 1024;
  t.height = 512;
  t.rgba.resize(std::size_t(t.width) * t.height * 4);
  for (int y = 0; y < t.height; ++y) {
    for (int x = 0; x < t.width; ++x) {
      std::uint8_t* px = &t.rgba[(std::size_t(y) * t.width + x) * 4];
      px[0] = x < 512 ? 200 : 0, px[1] = 10, px[2] = x < 512 ? 0 : 220, px[3] = 255;
    }
  }
  fit_texture(t, kMaxTextureSide);
  EXPECT_EQ(t.width, 256);
  EXPECT_EQ(t.height, 128);
  ASSERT_EQ(t.rgba.size(), 256u * 128u * 4u);
  const std::uint8_t* left = &t.rgba[(64 * 256 + 10) * 4];
  const std::uint8_t* right = &t.rgba[(64 * 256 + 240) * 4];
  EXPECT_EQ(left[0], 200);
  EXPECT_EQ(left[2], 0);
  EXPECT_EQ(right[0], 0);
  EXPECT_EQ(right[2], 220);
  // Small textures are left alone.
  Texture small;
  small.width = 100;
  small.height = 40;
  small.rgba.assign(100 * 40 * 4, 7);
  const Texture copy = small;
  fit_texture(small, kMaxTextureSide);
  EXPECT_EQ(small.width, 100);
  EXPECT_EQ(small.rgba, copy.rgba);
}

TEST(FoldTextures, MeanColourTimesBaseColourAndNoUvs) {
  ImportedModel m;
  Texture t;
  t.width = 2;
  t.height = 1;
  t.rgba = {255, 0, 0, 255, 0, 0, 255, 255};
  m.textures.push_back(t);
  Material mat;
  mat.base_color = {1, 1, 0.5f, 1};
  mat.texture = 0;
  m.materials.push_back(mat);
  MeshPart part;
  part.uvs = {{0, 0}};
  m.model.parts.push_back(part);
  fold_textures(m);
  EXPECT_TRUE(m.textures.empty());
  EXPECT_EQ(m.materials[0].texture, -1);
  EXPECT_TRUE(m.materials[0].base_color.isApprox(Eigen::Vector4f(0.5f, 0, 0.25f, 1), 1e-5f));
  EXPECT_TRUE(m.model.parts[0].uvs.empty());
}

TEST(Sh3dPack, TexturesKeptWithinTheBudget) {
  if (!have_sh3d()) GTEST_SKIP() << "sweethome3d-furniture is not installed";
  auto made = make_sh3d_pack(kSh3dFurnitureDir);
  ASSERT_TRUE(made) << made.error().message;
  int textured = 0, real = 0, resized = 0;
  for (const auto& kind : asset_kinds()) {
    for (int v = 0; v < (*made)->variants(kind.name); ++v) {
      auto a = (*made)->get(kind.name, v);
      ASSERT_TRUE(a) << a.error().message;
      if ((*a)->source.find("sweethome3d") == std::string::npos) continue;
      ++real;
      const ImportedModel& g = (*a)->geometry;
      textured += !g.textures.empty();
      for (const Texture& t : g.textures) {
        SCOPED_TRACE((*a)->source + " " + t.source);
        EXPECT_LE(std::max(t.width, t.height), kMaxTextureSide);
        EXPECT_GT(std::min(t.width, t.height), 0);
        EXPECT_EQ(t.rgba.size(), std::size_t(t.width) * t.height * 4);
        resized += std::max(t.width, t.height) == kMaxTextureSide;
      }
      // A textured material's parts carry uvs for every vertex.
      for (const MeshPart& part : g.model.parts) {
        if (g.materials[part.material].texture >= 0) {
          EXPECT_EQ(part.uvs.size(), part.positions.size()) << (*a)->source;
        }
      }
    }
  }
  std::cout << textured << " of " << real << " models textured, " << resized
            << " textures at the budget\n";
  EXPECT_GT(textured, 20);
  EXPECT_GT(resized, 0);
}

}  // namespace
}  // namespace datnav::scenes
