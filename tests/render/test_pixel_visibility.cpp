#include "datnav/render/pixel_visibility.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "datnav/assets/mesh_import.h"
#include "datnav/scenes/primitive_room.h"
#include "hand_room.h"
#include "render_test_scene.h"
#include "test_files.h"

namespace datnav {
namespace {

// 4 x 4 frame at 90 deg: pixel (u, v) looks along x = (u - 1.5) / 2,
// y = (1.5 - v) / 2, so its distance is depth * sqrt(1 + x^2 + y^2).
Frame hand_frame() {
  Frame f;
  f.width = f.height = 4;
  f.vertical_fov_deg = 90;
  f.instance.assign(16, kInstanceBackground);
  f.depth.assign(16, 0.0f);
  auto set = [&](int u, int v, int id, float depth) {
    f.instance[v * 4 + u] = id;
    f.depth[v * 4 + u] = depth;
  };
  set(0, 0, 0, 1.2f);   // corner: 1.2 * sqrt(2.125) = 1.749 m -> far
  set(1, 1, 0, 1.4f);   // 1.4 * sqrt(1.125) = 1.485 m -> near
  set(2, 1, 0, 1.45f);  // 1.538 m -> far
  set(3, 3, 1, 0.5f);
  set(2, 2, kInstanceArchitecture, 1.0f);
  return f;
}

TEST(PixelVisibility, CountsPixelsDistancesAndBoxes) {
  const auto counts = count_object_pixels(hand_frame(), 3, 1.5f);
  ASSERT_EQ(counts.size(), 3u);
  EXPECT_EQ(counts[0].pixels, 3);
  EXPECT_EQ(counts[0].near_pixels, 1);
  EXPECT_EQ(counts[0].x0, 0);
  EXPECT_EQ(counts[0].y0, 0);
  EXPECT_EQ(counts[0].x1, 3);
  EXPECT_EQ(counts[0].y1, 2);
  EXPECT_EQ(counts[1].pixels, 1);
  EXPECT_EQ(counts[1].near_pixels, 1);
  EXPECT_EQ(counts[2].pixels, 0);
}

// Without distances: the same pixels and boxes, no near pixels.
TEST(PixelVisibility, CountsWithoutDistancesKeepPixelsAndBoxes) {
  const auto with = count_object_pixels(hand_frame(), 3, 1.5f);
  const auto without = count_object_pixels(hand_frame(), 3);
  ASSERT_EQ(without.size(), 3u);
  for (std::size_t o = 0; o < 3; ++o) {
    EXPECT_EQ(without[o].pixels, with[o].pixels) << o;
    EXPECT_EQ(without[o].near_pixels, 0) << o;
    EXPECT_EQ(without[o].x0, with[o].x0) << o;
    EXPECT_EQ(without[o].y0, with[o].y0) << o;
    EXPECT_EQ(without[o].x1, with[o].x1) << o;
    EXPECT_EQ(without[o].y1, with[o].y1) << o;
  }
  EXPECT_EQ(without[0].pixels, 3);
  EXPECT_EQ(without[0].x1, 3);
}

TEST(PixelVisibility, NeedsNPixelsWithinTheRadius) {
  PixelVisibilityConfig config;
  EXPECT_EQ(pixel_visible_objects(hand_frame(), 3, config), (std::vector<int>{0, 1}));
  config.min_pixels = 2;
  EXPECT_TRUE(pixel_visible_objects(hand_frame(), 3, config).empty());
  config.min_pixels = 1;
  config.max_distance_m = 1.0f;
  EXPECT_EQ(pixel_visible_objects(hand_frame(), 3, config), (std::vector<int>{1}));
}

RenderConfig size(int px) {
  RenderConfig c;
  c.width = c.height = px;
  return c;
}

TEST(PixelVisibility, RenderedBoxNearAndFar) {
  // Near face of a 0.4 m box centred 1.2 m ahead is at 1.0 m; at 2.2 m it is 2.0 m away.
  for (float z : {1.2f, 2.2f}) {
    const Scene scene = testing::make_box_scene({0, 1.5f, z}, {0.4f, 0.4f, 0.4f});
    DATNAV_RENDERER(r, scene, size(100));
    const Frame& f = r.render(AgentPose{}, ProtocolConfig{});
    const auto visible = pixel_visible_objects(f, 1);
    EXPECT_EQ(visible.empty(), z > 2.0f) << z;
    EXPECT_GT(count_object_pixels(f, 1, 1.5f)[0].pixels, 0);
  }
}

void print(const char* name, const VisibilityAgreement& a) {
  std::printf(
      "%s: %ld states, %ld pairs, both %ld, ray only %ld, pixel only %ld, agreement %.4f, "
      "positive agreement %.4f\n",
      name, a.states, a.pairs, a.both, a.ray_only, a.pixel_only, a.agreement(),
      a.positive_agreement());
  for (const auto& e : a.examples)
    std::printf("  %s object %d ray %d near pixels %d\n", e.state.c_str(), e.object,
                int(e.ray_visible), e.near_pixels);
}

// The two visibility tests over every reachable state: the pixel test sees
// every surface point while the ray test samples 25 points per object, so
// "pixel only" slivers are expected; "ray only" would mean a rendering bug.
TEST(PixelVisibility, AgreesWithRayVisibilityOnTheHandRoom) {
  auto world = make_world(testing::make_hand_room());
  ASSERT_TRUE(world) << world.error().message;
  DATNAV_RENDERER(r, *(*world)->scene, size(300));
  const VisibilityAgreement a = compare_with_ray_visibility(**world, r, {}, 1, 5);
  print("hand room", a);
  EXPECT_EQ(a.states, (*world)->graph.state_count());
  EXPECT_GT(a.both, 100);
  EXPECT_GE(a.agreement(), 0.95);
  EXPECT_LE(a.ray_only, a.pairs / 200 + 2);
}

TEST(PixelVisibility, AgreesWithRayVisibilityOnTheDefaultScene) {
  auto world = make_world(scenes::make_primitive_room());
  ASSERT_TRUE(world) << world.error().message;
  DATNAV_RENDERER(r, *(*world)->scene, size(300));
  const VisibilityAgreement a = compare_with_ray_visibility(**world, r, {}, 3, 5);
  print("default scene (every 3rd state)", a);
  EXPECT_GT(a.both, 100);
  EXPECT_GE(a.agreement(), 0.95);
  EXPECT_LE(a.ray_only, a.pairs / 200 + 2);
}

// Real meshes (ReplicaCAD chair twice, kitchen counter) in a 5 x 7 m default room.
Scene real_mesh_room() {
  scenes::PrimitiveRoomConfig config;
  config.width = 5;
  config.depth = 7;
  Scene scene = scenes::make_primitive_room(config);
  auto place = [&](const ImportedModel& m, const char* id, const char* category, float x, float z) {
    SceneObject o;
    o.id = id;
    o.category = category;
    o.model = add_model(scene, m.model, m.materials, m.textures);
    o.transform =
        Eigen::Translation3f(x, -m.model.bounds.min().y(), z) * Eigen::Affine3f::Identity();
    scene.objects.push_back(o);
  };
  auto chair = import_mesh(testing::shared_asset("chair.glb"), {});
  auto counter = import_mesh(testing::shared_asset("kitchen_counter.glb"), {});
  EXPECT_TRUE(chair && counter);
  if (chair && counter) {
    place(*chair, "Chair_1", "Chair", 1.5f, 5.5f);
    place(*chair, "Chair_2", "Chair", 3.5f, 1.2f);
    place(*counter, "Shelf_1", "Shelf", 2.5f, 6.6f);
  }
  scene.compute_bounds();
  return scene;
}

TEST(PixelVisibility, AgreesWithRayVisibilityOnRealMeshes) {
  auto world = make_world(real_mesh_room());
  ASSERT_TRUE(world) << world.error().message;
  DATNAV_RENDERER(r, *(*world)->scene, size(300));
  const VisibilityAgreement a = compare_with_ray_visibility(**world, r, {}, 3, 5);
  print("real meshes (every 3rd state)", a);
  EXPECT_GT(a.both, 100);
  EXPECT_GE(a.agreement(), 0.95);
  EXPECT_LE(a.ray_only, a.pairs / 200 + 2);
}

}  // namespace
}  // namespace datnav
