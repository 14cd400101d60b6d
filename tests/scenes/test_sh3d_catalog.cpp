#include "datnav/scenes/sh3d_catalog.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "datnav/assets/mesh_import.h"

namespace datnav {
namespace {

TEST(Properties, ParsesJavaPropertiesSyntax) {
  const auto p = scenes::parse_properties(
      "# comment\n! also\nname#1=Toaster\nwidth#1 = 27.0\nlong=a \\\n   "
      "b\nescaped=caf\\u00e9\\=x\n\nkey:value\n");
  ASSERT_EQ(p.size(), 5u);
  EXPECT_EQ(p[0], std::make_pair(std::string("name#1"), std::string("Toaster")));
  EXPECT_EQ(p[1].second, "27.0");
  EXPECT_EQ(p[2].second, "a b");
  EXPECT_EQ(p[3].second, "caf\xc3\xa9=x");
  EXPECT_EQ(p[4].first, "key");
}

class Sh3dPackage : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(std::string(scenes::kSh3dFurnitureDir) + "/Scopia.sh3f")) {
      GTEST_SKIP() << "sweethome3d-furniture is not installed (tools/install-deps.sh installs it)";
    }
  }
};

TEST_F(Sh3dPackage, CatalogueListsAbout820Models) {
  std::size_t total = 0;
  for (const auto& archive : scenes::sh3d_archives()) {
    auto entries = scenes::read_sh3d_catalog(archive);
    ASSERT_TRUE(entries.ok()) << entries.error().message;
    total += entries->size();
  }
  EXPECT_GT(total, 700u);
  EXPECT_LT(total, 1000u);
}

TEST_F(Sh3dPackage, ToasterLoadsFromTheArchiveWithItsCatalogueSize) {
  auto entries = scenes::read_sh3d_catalog(std::string(scenes::kSh3dFurnitureDir) + "/Scopia.sh3f");
  ASSERT_TRUE(entries.ok()) << entries.error().message;
  const scenes::CatalogEntry* toaster = nullptr;
  for (const auto& e : *entries) {
    if (e.name == "Toaster") toaster = &e;
  }
  ASSERT_NE(toaster, nullptr);
  // The catalogue: width 27.0, depth 15.5, height 17.4 cm.
  EXPECT_FLOAT_EQ(toaster->width_cm, 27.0f);
  EXPECT_FLOAT_EQ(toaster->depth_cm, 15.5f);
  EXPECT_FLOAT_EQ(toaster->height_cm, 17.4f);
  EXPECT_EQ(toaster->creator, "Scopia");
  EXPECT_FALSE(toaster->license.empty());
  auto model = import_mesh(toaster->mesh_path(), toaster->import_options());
  ASSERT_TRUE(model.ok()) << model.error().message;
  const Eigen::Vector3f size = model->model.bounds.sizes();
  EXPECT_NEAR(size.x(), 0.270f, 1e-4f);
  EXPECT_NEAR(size.y(), 0.174f, 1e-4f);
  EXPECT_NEAR(size.z(), 0.155f, 1e-4f);
  EXPECT_NEAR(model->model.bounds.min().y(), 0.0f, 1e-5f);
  EXPECT_GT(model->model.triangle_count(), 100u);
  EXPECT_FALSE(model->materials.empty());
  // Independent check of orientation: the file's own proportions (before the
  // resize) already match width : height : depth, so width is along x and
  // height along y, not a rotated reading.
  auto raw = import_mesh(toaster->mesh_path(), {});
  ASSERT_TRUE(raw.ok());
  const Eigen::Vector3f r = raw->model.bounds.sizes();
  EXPECT_NEAR(r.x() / r.y(), 27.0f / 17.4f, 0.1f * 27.0f / 17.4f);
  EXPECT_NEAR(r.z() / r.y(), 15.5f / 17.4f, 0.1f * 15.5f / 17.4f);
}

TEST(Sh3dCatalogue, MissingOrWrongArchive) {
  auto missing = scenes::read_sh3d_catalog("/nonexistent/x.sh3f");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("/nonexistent/x.sh3f"), std::string::npos);
  auto not_zip = scenes::read_sh3d_catalog("/proc/version");
  ASSERT_FALSE(not_zip.ok());
  EXPECT_NE(not_zip.error().message.find("PluginFurnitureCatalog"), std::string::npos);
}

}  // namespace
}  // namespace datnav
