#include "datnav/assets/scene.h"

#include <gtest/gtest.h>

#include "hand_room.h"

namespace datnav {
namespace {

TEST(Scene, BoxModelHasTwelveOutwardTriangles) {
  const Model box = make_box_model({1, 2, 3}, {0.5f, 1, 1.5f}, 0);
  EXPECT_EQ(box.triangle_count(), 12u);
  EXPECT_TRUE(box.bounds.min().isApprox(Eigen::Vector3f(0, 0, 0)));
  EXPECT_TRUE(box.bounds.max().isApprox(Eigen::Vector3f(1, 2, 3)));
  // Each triangle's winding normal points away from the centre.
  const MeshPart& part = box.parts[0];
  for (std::size_t i = 0; i < part.indices.size(); i += 3) {
    const Eigen::Vector3f a = part.positions[part.indices[i]];
    const Eigen::Vector3f b = part.positions[part.indices[i + 1]];
    const Eigen::Vector3f c = part.positions[part.indices[i + 2]];
    const Eigen::Vector3f n = (b - a).cross(c - a);
    EXPECT_GT(n.dot((a + b + c) / 3 - Eigen::Vector3f(0.5f, 1, 1.5f)), 0) << "triangle " << i / 3;
    EXPECT_GT(n.dot(part.normals[part.indices[i]]), 0);
  }
}

TEST(Scene, BoundsAndTriangleCounts) {
  const Scene scene = testing::make_hand_room();
  EXPECT_EQ(scene.triangle_count(), 8u * 12u);
  EXPECT_NEAR(scene.bounds.min().x(), -0.1f, 1e-6);
  EXPECT_NEAR(scene.bounds.max().y(), 2.5f, 1e-6);
  const int can = scene.find_object("GarbageCan_0");
  ASSERT_EQ(can, 2);
  EXPECT_NEAR(scene.objects[can].world_bounds.max().z(), 2.5f, 1e-6);
  EXPECT_EQ(scene.find_object("nope"), -1);
}

TEST(Scene, AddModelRemapsMaterialsAndTextures) {
  Scene scene;
  scene.materials.resize(2);
  scene.textures.resize(1);
  Model model = make_box_model({1, 1, 1}, {0, 0, 0}, 1);
  std::vector<Material> materials(2);
  materials[1].texture = 0;
  std::vector<Texture> textures(1);
  const int index = add_model(scene, std::move(model), materials, textures);
  EXPECT_EQ(index, 0);
  EXPECT_EQ(scene.models[0].parts[0].material, 3);  // local 1 + 2 existing
  EXPECT_EQ(scene.materials[3].texture, 1);         // local 0 + 1 existing
}

}  // namespace
}  // namespace datnav
