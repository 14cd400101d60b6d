#include "datnav/render/renderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <thread>

#include "datnav/nav/world.h"
#include "datnav/scenes/asset_pack.h"
#include "datnav/scenes/room_generator.h"
#include "datnav/scenes/sh3d_catalog.h"
#include "render_test_scene.h"
#include "test_files.h"

namespace datnav {
namespace {

using testing::make_box_scene;

// Camera at (0, 1.5, 0), yaw 0 (forward +z, right -x), horizon 0.
ProtocolConfig protocol() { return ProtocolConfig{}; }
AgentPose origin_pose(int rotation = 0, int horizon = 0) {
  AgentPose p;
  p.rotation = rotation;
  p.horizon = horizon;
  return p;
}

RenderConfig config(int size) {
  RenderConfig c;
  c.width = c.height = size;
  return c;
}

struct PixelBox {
  int u0 = 1 << 30, v0 = 1 << 30, u1 = -1, v1 = -1;  // inclusive
  int count = 0;
};
PixelBox mask_box(const Frame& f, int id) {
  PixelBox b;
  for (int v = 0; v < f.height; ++v)
    for (int u = 0; u < f.width; ++u)
      if (f.instance_at(u, v) == id) {
        b.u0 = std::min(b.u0, u), b.v0 = std::min(b.v0, v);
        b.u1 = std::max(b.u1, u), b.v1 = std::max(b.v1, v);
        ++b.count;
      }
  return b;
}

// Box 0.4 m on a side centred at world (-0.5, 1.5, 2): 0.5 m to the camera's
// right. 200 px, 90 deg: tan = 1, pixel centre u + 0.5 = (x + 1) * 100.
// Nearest face at z = 1.8 spans right 0.3..0.7 -> x in [0.1667, 0.3889];
// its far edge at z = 2.2, right 0.3 -> x = 0.1364, so the mask spans
// x in [0.1364, 0.3889]: u + 0.5 in [113.64, 138.89] -> columns 114..138.
// Vertically +-0.2 m at z = 1.8 -> y in [-0.1111, 0.1111]: rows
// v + 0.5 in [88.89, 111.11] -> rows 89..110.
TEST(Renderer, BoxCoversTheProjectedPixels) {
  const Scene scene = make_box_scene({-0.5f, 1.5f, 2.0f}, {0.4f, 0.4f, 0.4f});
  DATNAV_RENDERER(r, scene, config(200));
  const Frame& f = r.render(origin_pose(), protocol());
  ASSERT_EQ(f.width, 200);
  ASSERT_EQ(f.instance.size(), 200u * 200u);
  const PixelBox b = mask_box(f, 0);
  EXPECT_EQ(b.u0, 114);
  EXPECT_EQ(b.u1, 138);
  EXPECT_EQ(b.v0, 89);
  EXPECT_EQ(b.v1, 110);
  // Near face fully labelled: columns 117..138 (u + 0.5 >= 116.67), rows 89..110.
  for (int v = 89; v <= 110; ++v)
    for (int u = 117; u <= 138; ++u) ASSERT_EQ(f.instance_at(u, v), 0) << u << "," << v;
  // Red box, lit: red dominates, green and blue stay 0.
  const std::uint8_t* px = &f.rgb[(100 * 200 + 128) * 3];
  EXPECT_GT(px[0], 100);
  EXPECT_EQ(px[1], 0);
  EXPECT_EQ(px[2], 0);
  // Below the horizon the floor (architecture), above it nothing.
  EXPECT_EQ(f.instance_at(20, 190), kInstanceArchitecture);
  EXPECT_EQ(f.instance_at(20, 10), kInstanceBackground);
  EXPECT_EQ(f.depth_at(20, 10), 0.0f);
}

TEST(Renderer, CentreDepthIsTheDistance) {
  const Scene scene = make_box_scene({0.0f, 1.5f, 2.0f}, {0.4f, 0.4f, 0.4f});
  DATNAV_RENDERER(r, scene, config(201));
  const Frame& f = r.render(origin_pose(), protocol());
  EXPECT_EQ(f.instance_at(100, 100), 0);
  EXPECT_NEAR(f.depth_at(100, 100), 1.8f, 0.01f);
  // Floor seen at row 190 of 201: y = 1 - 2 * 190.5 / 201 = -0.8955, the ray
  // meets y = 0 at planar depth 1.5 / 0.8955 = 1.675 m.
  EXPECT_NEAR(f.depth_at(5, 190), 1.5f / (2.0f * 190.5f / 201.0f - 1.0f), 0.01f);
}

TEST(Renderer, TurningAndLookingDownMoveTheBoxAsProjected) {
  // Box straight ahead of yaw 90 (along +x): at (2, 1.5, 0), near face x = 1.8.
  const Scene scene = make_box_scene({2.0f, 1.5f, 0.0f}, {0.4f, 0.4f, 0.4f});
  DATNAV_RENDERER(r, scene, config(200));
  EXPECT_EQ(mask_box(r.render(origin_pose(0, 0), protocol()), 0).count, 0);
  const PixelBox level = mask_box(r.render(origin_pose(90, 0), protocol()), 0);
  EXPECT_EQ(level.u0, 89);
  EXPECT_EQ(level.u1, 110);
  EXPECT_EQ(level.v0, 89);
  EXPECT_EQ(level.v1, 110);
  // Looking down 30 deg: the near face (x = 1.8, y 1.3..1.7) spans the angles
  // 30 -+ atan(0.2 / 1.8) above the view axis; row centre v + 0.5 = 100 (1 - tan a).
  const PixelBox down = mask_box(r.render(origin_pose(90, 30), protocol()), 0);
  const float half = std::atan(0.2f / 1.8f), pitch = float(M_PI) / 6;
  const float top = 100.0f * (1.0f - std::tan(pitch + half));     // 26.4
  const float bottom = 100.0f * (1.0f - std::tan(pitch - half));  // 56.2
  EXPECT_NEAR(down.v0 + 0.5f, top, 1.0f);
  EXPECT_NEAR(down.v1 + 0.5f, bottom, 1.0f);
  EXPECT_NEAR(0.5f * (down.u0 + down.u1 + 1), 100.0f, 0.6f);
}

TEST(Renderer, SameBytesTwiceAndAcrossRenderers) {
  const Scene scene = make_box_scene({-0.3f, 1.2f, 1.5f}, {0.3f, 0.5f, 0.2f});
  DATNAV_RENDERER(a, scene, config(128));
  DATNAV_RENDERER(b, scene, config(128));
  const Frame first = a.render(origin_pose(0, 30), protocol());
  const Frame& second = a.render(origin_pose(0, 30), protocol());
  EXPECT_EQ(first.rgb, second.rgb);
  EXPECT_EQ(first.depth, second.depth);
  EXPECT_EQ(first.instance, second.instance);
  const Frame& other = b.render(origin_pose(0, 30), protocol());
  EXPECT_EQ(first.rgb, other.rgb);
  EXPECT_EQ(first.instance, other.instance);
}

// Two renderers rendering at the same time on two threads give the bytes of
// one renderer alone.
TEST(Renderer, TwoRenderersInTwoThreads) {
  const Scene scene = make_box_scene({-0.3f, 1.2f, 1.5f}, {0.3f, 0.5f, 0.2f});
  DATNAV_RENDERER(reference, scene, config(96));
  const Frame expected = reference.render(origin_pose(0, 30), protocol());
  reference.release();
  DATNAV_RENDERER(a, scene, config(96));
  DATNAV_RENDERER(b, scene, config(96));
  a.release();
  b.release();
  bool same_a = true, same_b = true;
  auto work = [&](Renderer& r, bool& same) {
    for (int i = 0; i < 20; ++i) {
      const Frame& f = r.render(origin_pose(0, 30), protocol());
      same = same && f.rgb == expected.rgb && f.instance == expected.instance &&
             f.depth == expected.depth;
    }
    r.release();
  };
  std::thread ta(work, std::ref(a), std::ref(same_a));
  std::thread tb(work, std::ref(b), std::ref(same_b));
  ta.join();
  tb.join();
  EXPECT_TRUE(same_a);
  EXPECT_TRUE(same_b);
}

TEST(Renderer, MovedObjectsRenderWhereTheyAre) {
  // The box of BoxCoversTheProjectedPixels, built 1 m to the left and moved.
  const Scene scene = make_box_scene({0.5f, 1.5f, 2.0f}, {0.4f, 0.4f, 0.4f});
  DATNAV_RENDERER(r, scene, config(200));
  r.set_object_transform(0, Eigen::Translation3f(-0.5f, 1.5f, 2.0f) * Eigen::Affine3f::Identity());
  const PixelBox b = mask_box(r.render(origin_pose(), protocol()), 0);
  EXPECT_EQ(b.u0, 114);
  EXPECT_EQ(b.u1, 138);
  EXPECT_EQ(b.v0, 89);
  EXPECT_EQ(b.v1, 110);
  // Moved behind the camera: culled, not drawn.
  r.set_object_transform(0, Eigen::Translation3f(0, 1.5f, -2.0f) * Eigen::Affine3f::Identity());
  EXPECT_EQ(mask_box(r.render(origin_pose(), protocol()), 0).count, 0);
  EXPECT_EQ(r.stats().objects_drawn, 0);
}

TEST(Renderer, SensorsNotAskedForStayEmpty) {
  const Scene scene = make_box_scene({0, 1.5f, 2}, {0.4f, 0.4f, 0.4f});
  DATNAV_RENDERER(r, scene, config(64));
  const Frame& f = r.render(origin_pose(), protocol(), kSensorInstance);
  EXPECT_TRUE(f.rgb.empty());
  EXPECT_TRUE(f.depth.empty());
  EXPECT_EQ(f.instance.size(), 64u * 64u);
  const std::vector<std::int32_t> instance_only = f.instance;
  // Switching the written attachments back and forth changes nothing drawn.
  const Frame rgb_only = r.render(origin_pose(), protocol(), kSensorRgb);
  const Frame& all = r.render(origin_pose(), protocol());
  EXPECT_EQ(all.instance, instance_only);
  EXPECT_EQ(all.rgb, rgb_only.rgb);
  EXPECT_EQ(all.rgb[(32 * 64 + 32) * 3 + 1], 0);  // the red box in the centre
  EXPECT_GT(all.rgb[(32 * 64 + 32) * 3], 100);
}

// Two textured boxes side by side in front of the camera (yaw 0: +z ahead, the
// world's -x on the image's right): "Opaque" at x = +0.3 (image left) with an
// opaque texture, "CutOut" at x = -0.3 (image right) whose texture is
// transparent in its upper half (uv v < 0.5, image rows above the middle).
// The opaque one is drawn without a discard (its own shader variant), the
// cut-out one with it; each sensor reads the same bytes whatever else is asked.
TEST(Renderer, OpaqueAndCutOutTextures) {
  Scene scene = make_box_scene({0.3f, 1.5f, 2}, {0.4f, 0.4f, 0.4f});
  auto texture = [](bool cut_out) {
    Texture t;
    t.source = cut_out ? "<cut-out>" : "<opaque>";
    t.width = t.height = 4;
    for (int v = 0; v < 4; ++v)
      for (int u = 0; u < 4; ++u) {
        const std::uint8_t alpha = cut_out && v < 2 ? 0 : 255;
        t.rgba.insert(t.rgba.end(), {0, 255, 0, alpha});  // green
      }
    return t;
  };
  scene.textures = {texture(false), texture(true)};
  for (int t = 0; t < 2; ++t) {
    Material m;
    m.base_color = {1, 1, 1, 1};
    m.texture = t;
    scene.materials.push_back(m);
  }
  scene.models[1].parts[0].material = 2;  // the box of make_box_scene: opaque texture
  scene.models.push_back(scene.models[1]);
  scene.models.back().parts[0].material = 3;
  for (int model : {1, 2}) {
    MeshPart& part = scene.models[model].parts[0];
    part.uvs.clear();
    for (const Eigen::Vector3f& p : part.positions)  // planar: u from x, v from y (top: 0)
      part.uvs.emplace_back(0.5f - p.x() / 0.4f, 0.5f + p.y() / 0.4f);
  }
  scene.objects[0].id = "Opaque";
  SceneObject cut_out = scene.objects[0];
  cut_out.id = "CutOut";
  cut_out.model = 2;
  cut_out.transform = Eigen::Translation3f(-0.3f, 1.5f, 2) * Eigen::Affine3f::Identity();
  scene.objects.push_back(cut_out);
  scene.compute_bounds();
  DATNAV_RENDERER(r, scene, config(200));
  const Frame all = r.render(origin_pose(), protocol());
  // The near faces (z = 1.8) span columns 73..94 (box 0: world x 0.1..0.5,
  // right -0.5..-0.1) and 105..126 (box 1), rows 89..110: column 83 sees the
  // opaque box, column 116 the cut-out one.
  for (int v : {92, 107}) {
    EXPECT_EQ(all.instance_at(83, v), 0) << v;
    const std::uint8_t* px = &all.rgb[(v * 200 + 83) * 3];
    EXPECT_EQ(px[0], 0);
    EXPECT_GT(px[1], 100);  // green texture, lit
    EXPECT_EQ(px[2], 0);
  }
  EXPECT_EQ(all.instance_at(116, 107), 1);  // lower half: opaque texels
  EXPECT_GT(all.rgb[(107 * 200 + 116) * 3 + 1], 100);
  EXPECT_EQ(all.instance_at(116, 92), kInstanceBackground);  // upper half cut out
  EXPECT_EQ(all.depth_at(116, 92), 0.0f);
  EXPECT_EQ(r.render(origin_pose(), protocol(), kSensorRgb).rgb, all.rgb);
  EXPECT_EQ(r.render(origin_pose(), protocol(), kSensorDepth).depth, all.depth);
  EXPECT_EQ(r.render(origin_pose(), protocol(), kSensorInstance).instance, all.instance);
  EXPECT_EQ(r.render(origin_pose(), protocol(), kSensorRgb | kSensorDepth).rgb, all.rgb);

  // The bare loops over the same triangles: untextured, everything the
  // constant grey in one draw; textured, one draw per texture group (floor,
  // opaque, cut-out) with the bare texel, unlit, and the cut-out still cut out.
  const Frame& bare = r.render(origin_pose(), protocol(), kSensorRgb);
  const CameraFrame camera = camera_frame(origin_pose(), protocol());
  auto pixel = [&](int u, int v) {
    const std::uint8_t* px = &bare.rgb[(v * 200 + u) * 3];
    return std::array<int, 3>{px[0], px[1], px[2]};
  };
  r.render_bare(camera, protocol().vertical_fov_deg, Renderer::BareLoop::kUntextured);
  EXPECT_EQ(r.stats().draw_calls, 1);
  EXPECT_EQ(r.stats().triangles, 36u);
  EXPECT_EQ(pixel(83, 92), (std::array<int, 3>{204, 204, 204}));
  EXPECT_EQ(pixel(116, 92), (std::array<int, 3>{204, 204, 204}));
  r.render_bare(camera, protocol().vertical_fov_deg, Renderer::BareLoop::kTextured);
  EXPECT_EQ(r.stats().draw_calls, 3);
  EXPECT_EQ(r.stats().triangles, 36u);
  EXPECT_EQ(pixel(83, 92), (std::array<int, 3>{0, 255, 0}));
  EXPECT_EQ(pixel(116, 107), (std::array<int, 3>{0, 255, 0}));
  EXPECT_EQ(pixel(116, 92), (std::array<int, 3>{0, 0, 0}));        // cut out: background
  EXPECT_EQ(pixel(20, 190), (std::array<int, 3>{204, 204, 204}));  // untextured floor
  // The renderer draws as before after either bare loop.
  EXPECT_EQ(r.render(origin_pose(), protocol()).rgb, all.rgb);
}

// Instance ids of many objects: up to 254 objects the ids travel as the colour's
// alpha (codes id + 2), beyond that in their own integer attachment; both give
// every object its id (254: the largest code, 255; 300: the other path),
// whichever sensors are asked for, and the background and architecture theirs.
TEST(Renderer, InstanceIdsOfManyObjects) {
  for (const int objects : {254, 300}) {
    Scene scene = make_box_scene({0, 1.5f, 3}, {0.08f, 0.08f, 0.08f});
    scene.objects.clear();
    // A wall of boxes 3 m ahead: 20 columns x 15 rows, 0.15 m apart.
    auto centre = [](int i) {
      return Eigen::Vector3f(-1.425f + 0.15f * float(i % 20), 1.5f - 1.05f + 0.15f * float(i / 20),
                             3.0f);
    };
    for (int i = 0; i < objects; ++i) {
      SceneObject box;
      box.id = "Bowl_" + std::to_string(i);
      box.category = "Bowl";
      box.model = 1;
      box.transform = Eigen::Translation3f(centre(i)) * Eigen::Affine3f::Identity();
      scene.objects.push_back(box);
    }
    scene.compute_bounds();
    DATNAV_RENDERER(r, scene, config(300));
    const Frame all = r.render(origin_pose(), protocol());
    for (int i = 0; i < objects; ++i) {
      // Camera at (0, 1.5, 0) facing +z, right -x, tan = 1: u + 0.5 = (1 - x / z) * 150.
      const Eigen::Vector3f c = centre(i);
      const int u = int(std::floor((1.0f - c.x() / c.z()) * 150.0f));
      const int v = int(std::floor((1.0f - (c.y() - 1.5f) / c.z()) * 150.0f));
      ASSERT_EQ(all.instance_at(u, v), i) << objects << " objects, object " << i;
      ASSERT_GT(all.rgb[(std::size_t(v) * 300 + u) * 3], 100) << i;  // red
    }
    EXPECT_EQ(all.instance_at(150, 5), kInstanceBackground);
    EXPECT_EQ(all.instance_at(150, 295), kInstanceArchitecture);
    EXPECT_EQ(r.render(origin_pose(), protocol(), kSensorInstance).instance, all.instance);
    EXPECT_EQ(r.render(origin_pose(), protocol(), kSensorInstance | kSensorDepth).instance,
              all.instance);
    EXPECT_EQ(r.render(origin_pose(), protocol(), kSensorRgb).rgb, all.rgb);
  }
}

// Timing the stages changes no byte; each buffer read back has its time and
// the others stay 0; without timing every stage time is 0.
TEST(Renderer, StageTimesChangeNothingDrawn) {
  const Scene scene = make_box_scene({0, 1.5f, 2}, {0.4f, 0.4f, 0.4f});
  DATNAV_RENDERER(plain, scene, config(96));
  RenderConfig timed_config = config(96);
  timed_config.time_stages = true;
  DATNAV_RENDERER(timed, scene, timed_config);
  const Frame reference = plain.render(origin_pose(0, 30), protocol());
  const RenderStats untimed = plain.stats();
  EXPECT_EQ(untimed.submit_ms + untimed.raster_ms + untimed.read_rgb_ms + untimed.read_instance_ms +
                untimed.read_depth_ms,
            0.0);
  const Frame& f = timed.render(origin_pose(0, 30), protocol());
  EXPECT_EQ(f.rgb, reference.rgb);
  EXPECT_EQ(f.depth, reference.depth);
  EXPECT_EQ(f.instance, reference.instance);
  const RenderStats& s = timed.stats();
  for (const double ms :
       {s.submit_ms, s.raster_ms, s.read_rgb_ms, s.read_instance_ms, s.read_depth_ms}) {
    EXPECT_GT(ms, 0.0);
    EXPECT_LT(ms, 10000.0);
  }
  timed.render(origin_pose(0, 30), protocol(), kSensorDepth);
  EXPECT_EQ(timed.stats().read_rgb_ms, 0.0);
  EXPECT_EQ(timed.stats().read_instance_ms, 0.0);
  EXPECT_GT(timed.stats().read_depth_ms, 0.0);
}

TEST(Renderer, CullingDropsObjectsBehindTheCamera) {
  const Scene scene = make_box_scene({0, 1.5f, -2}, {0.4f, 0.4f, 0.4f});
  DATNAV_RENDERER(r, scene, config(64));
  r.render(origin_pose(), protocol());
  EXPECT_EQ(r.stats().objects_drawn, 0);
  EXPECT_EQ(r.stats().triangles, 12u);  // the floor box only
  r.render(origin_pose(180, 0), protocol());
  EXPECT_EQ(r.stats().objects_drawn, 1);
  EXPECT_EQ(r.stats().triangles, 24u);
  // Floor and box follow each other in the index buffer: one draw, one range.
  EXPECT_EQ(r.stats().draw_calls, 1);
  EXPECT_EQ(r.stats().index_ranges, 1);
  EXPECT_EQ(r.scene_triangles(), 24u);
}

// Pixels that differ between two frames of one size: in any of RGB, depth
// and instance id, and in the instance id alone.
struct FrameDiff {
  long pixels = 0;
  long instance = 0;
};
FrameDiff diff(const Frame& a, const Frame& b) {
  FrameDiff d;
  for (std::size_t i = 0; i < a.instance.size(); ++i) {
    const bool id = a.instance[i] != b.instance[i];
    d.instance += id;
    d.pixels += id || a.depth[i] != b.depth[i] ||
                !std::equal(&a.rgb[3 * i], &a.rgb[3 * i] + 3, &b.rgb[3 * i]);
  }
  return d;
}

// RenderConfig::cull_back_faces on (it is off by default).
RenderConfig culling(int size) {
  RenderConfig c = config(size);
  c.cull_back_faces = true;
  return c;
}
RenderConfig both_sides(int size) { return config(size); }

// The floor box and the red box are closed and wound outwards (make_box_model),
// and the camera is outside both: all 24 triangles are drawn with their back
// faces culled, and every byte is as with both sides drawn.
TEST(Renderer, BackFacesOfClosedBoxesAreCulledWithTheSameImage) {
  const Scene scene = make_box_scene({-0.5f, 1.5f, 2.0f}, {0.4f, 0.4f, 0.4f});
  DATNAV_RENDERER(r, scene, culling(200));
  DATNAV_RENDERER(ref, scene, both_sides(200));
  for (int rotation : {0, 45, 90}) {
    for (int horizon : {0, 30}) {
      const Frame a = r.render(origin_pose(rotation, horizon), protocol());
      const Frame& b = ref.render(origin_pose(rotation, horizon), protocol());
      EXPECT_EQ(diff(a, b).pixels, 0) << rotation << " " << horizon;
      EXPECT_EQ(r.stats().face_culled_triangles, r.stats().triangles);
      EXPECT_EQ(ref.stats().face_culled_triangles, 0u);
    }
  }
  EXPECT_GT(mask_box(r.render(origin_pose(), protocol()), 0).count, 500);
  EXPECT_EQ(r.stats().face_culled_triangles, 24u);
}

// A camera inside a closed box sees its inside faces (which face away from
// it): that box is drawn with both sides, the floor below it is culled.
TEST(Renderer, ACameraInsideAClosedBoxSeesItsInside) {
  const Scene scene = make_box_scene({0, 1.5f, 0}, {4, 2, 4});
  DATNAV_RENDERER(r, scene, culling(64));
  DATNAV_RENDERER(ref, scene, both_sides(64));
  const Frame a = r.render(origin_pose(0, 30), protocol());
  EXPECT_EQ(r.stats().face_culled_triangles, 12u);  // the floor only
  EXPECT_EQ(diff(a, ref.render(origin_pose(0, 30), protocol())).pixels, 0);
  // Every pixel is the box's inside or the floor through its bottom: nothing
  // is background.
  for (std::int32_t id : a.instance) EXPECT_NE(id, kInstanceBackground);
  EXPECT_GT(mask_box(a, 0).count, 64 * 64 / 2);
}

// The near plane (0.02 m) cuts a box whose face is 0.01 m in front of the
// camera, showing its inside: drawn with both sides. At 0.1 m it is culled.
TEST(Renderer, ABoxTheNearPlaneCutsKeepsItsBackFaces) {
  for (float gap : {0.01f, 0.1f}) {
    const Scene scene = make_box_scene({0, 1.5f, gap + 0.5f}, {1, 1, 1});
    DATNAV_RENDERER(r, scene, culling(64));
    DATNAV_RENDERER(ref, scene, both_sides(64));
    const Frame a = r.render(origin_pose(), protocol());
    EXPECT_EQ(r.stats().face_culled_triangles, gap < 0.02f ? 12u : 24u) << gap;
    EXPECT_EQ(diff(a, ref.render(origin_pose(), protocol())).pixels, 0) << gap;
    EXPECT_EQ(mask_box(a, 0).count, 64 * 64) << gap;  // the box fills the view
  }
}

// A mirroring transform reverses the winding: the box is drawn with both
// sides (and looks the same, being symmetric), and culled again once the
// transform is a plain one.
TEST(Renderer, AMirroredObjectIsDrawnWithBothSides) {
  const Scene scene = make_box_scene({-0.5f, 1.5f, 2.0f}, {0.4f, 0.4f, 0.4f});
  DATNAV_RENDERER(r, scene, culling(200));
  const int pixels = mask_box(r.render(origin_pose(), protocol()), 0).count;
  EXPECT_EQ(r.stats().face_culled_triangles, 24u);
  const Eigen::Affine3f mirrored =
      Eigen::Translation3f(-0.5f, 1.5f, 2.0f) * Eigen::Scaling(-1.0f, 1.0f, 1.0f);
  r.set_object_transform(0, mirrored);
  const PixelBox b = mask_box(r.render(origin_pose(), protocol()), 0);
  EXPECT_EQ(r.stats().face_culled_triangles, 12u);  // the floor only
  EXPECT_EQ(b.count, pixels);
  EXPECT_EQ(b.u0, 114);
  EXPECT_EQ(b.u1, 138);
  r.set_object_transform(0, Eigen::Translation3f(-0.5f, 1.5f, 2.0f) * Eigen::Affine3f::Identity());
  EXPECT_EQ(mask_box(r.render(origin_pose(), protocol()), 0).count, pixels);
  EXPECT_EQ(r.stats().face_culled_triangles, 24u);
}

// A top-down map's near plane is its cut through the walls: both sides drawn.
TEST(Renderer, TopDownMapsDrawBothSides) {
  const Scene scene = make_box_scene({1.0f, 0.5f, 2.0f}, {0.4f, 1.0f, 0.4f});
  DATNAV_RENDERER(r, scene, culling(64));
  r.render_top_down(TopDownConfig{});
  EXPECT_GT(r.stats().triangles, 0u);
  EXPECT_EQ(r.stats().face_culled_triangles, 0u);
}

// Real meshes (a Habitat room and a Sweet Home 3D room): culling takes a
// share of the triangles, and the images stay those drawn with both sides
// except where a back face won a depth tie by rounding along the edge it
// shares with a front face, or poked out of a mesh that passes through
// itself: a few pixels per frame, of the same object (measured here: 2 of
// 562,176 pixels and 110 of 2,064,384, no instance id).
void expect_culling_keeps_images(const Scene& scene, const std::vector<AgentPose>& poses,
                                 const ProtocolConfig& protocol, const std::string& name) {
  DATNAV_RENDERER(r, scene, culling(96));
  DATNAV_RENDERER(ref, scene, both_sides(96));
  long pixels = 0, differ = 0, instance = 0;
  std::size_t culled = 0, triangles = 0;
  for (const AgentPose& pose : poses) {
    const Frame a = r.render(pose, protocol);
    const FrameDiff d = diff(a, ref.render(pose, protocol));
    pixels += long(a.instance.size());
    differ += d.pixels;
    instance += d.instance;
    culled += r.stats().face_culled_triangles;
    triangles += r.stats().triangles;
  }
  std::printf("%s: %zu poses, %.1f %% of the triangles culled, %ld of %ld pixels differ, %ld ids\n",
              name.c_str(), poses.size(), 100.0 * double(culled) / double(triangles), differ,
              pixels, instance);
  EXPECT_GT(double(culled), 0.05 * double(triangles)) << name;
  EXPECT_LE(double(differ), 2e-4 * double(pixels)) << name;
  EXPECT_LE(double(instance), 1e-5 * double(pixels)) << name;
}

// Habitat's simple_room.glb (z-up), opened as a world.
Expected<std::unique_ptr<World>> open_simple_room() {
  WorldOptions options;
  options.load.up = UpAxis::Z;
  return open_world(testing::shared_asset("simple_room.glb"), options);
}

TEST(Renderer, BackFaceCullingKeepsTheImagesOfRealScenes) {
  auto world = open_simple_room();
  ASSERT_TRUE(world) << world.error().message;
  const World& w = **world;
  std::vector<AgentPose> poses;
  for (int s = 0; s < w.graph.state_count(); s += std::max(1, w.graph.state_count() / 60))
    poses.push_back(w.graph.pose(s));
  expect_culling_keeps_images(*w.scene, poses, w.protocol, "simple_room.glb");
}

TEST(Renderer, BackFaceCullingKeepsTheImagesOfASweetHome3DRoom) {
  auto pack = scenes::make_sh3d_pack(scenes::kSh3dFurnitureDir);
  ASSERT_TRUE(pack) << pack.error().message;
  scenes::GenerateConfig c;
  c.type = RoomType::Bedroom;
  c.floorplan = 1;
  auto room = scenes::generate_room(**pack, c);
  ASSERT_TRUE(room) << room.error().message;
  const Scene& scene = room->scene;
  const ProtocolConfig protocol;
  std::vector<AgentPose> poses;  // every metre of the floor, four headings, looking down 30
  for (float x = scene.bounds.min().x() + 0.5f; x < scene.bounds.max().x(); x += 1.0f)
    for (float z = scene.bounds.min().z() + 0.5f; z < scene.bounds.max().z(); z += 1.0f)
      for (int rotation = 0; rotation < 360; rotation += 90) {
        AgentPose p;
        p.ix = int(std::lround(x / protocol.grid_size));
        p.iz = int(std::lround(z / protocol.grid_size));
        p.rotation = rotation;
        p.horizon = 30;
        poses.push_back(p);
      }
  expect_culling_keeps_images(scene, poses, protocol, "sh3d bedroom_01");
}

// Independent cross-check on a real mesh: for sampled pixels the rendered
// planar depth equals the Bullet ray distance through that pixel times the
// cosine to the view axis.
TEST(Renderer, DepthMatchesBulletRaysOnARealMesh) {
  auto world = open_simple_room();
  ASSERT_TRUE(world) << world.error().message;
  const World& w = **world;
  DATNAV_RENDERER(r, *w.scene, config(96));
  int compared = 0;
  for (int s = 0; s < w.graph.state_count(); s += std::max(1, w.graph.state_count() / 12)) {
    const AgentPose pose = w.graph.pose(s);
    const CameraFrame cam = camera_frame(pose, w.protocol);
    const Frame& f = r.render(pose, w.protocol);
    for (int v = 3; v < 96; v += 11) {
      for (int u = 5; u < 96; u += 13) {
        const Eigen::Vector3f ray = pixel_ray(cam, w.protocol.vertical_fov_deg, 96, 96, u, v);
        const auto hit = w.physics.ray_cast(cam.position, cam.position + 30.0f * ray);
        if (!hit) {
          EXPECT_EQ(f.depth_at(u, v), 0.0f);
          continue;
        }
        const float planar = (hit->point - cam.position).dot(cam.forward);
        // Pixels on an edge between two surfaces may legitimately differ.
        const float neighbour_spread =
            std::abs(f.depth_at(std::min(u + 1, 95), v) - f.depth_at(std::max(u - 1, 0), v)) +
            std::abs(f.depth_at(u, std::min(v + 1, 95)) - f.depth_at(u, std::max(v - 1, 0)));
        if (neighbour_spread > 0.3f) continue;
        EXPECT_NEAR(f.depth_at(u, v), planar, 0.03f) << "state " << s << " pixel " << u << "," << v;
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 300);
}

TEST(Renderer, TopDownMapsWorldToPixels) {
  const Scene scene = make_box_scene({1.0f, 0.5f, 2.0f}, {0.4f, 1.0f, 0.4f});
  DATNAV_RENDERER(r, scene, config(64));
  TopDownConfig c;
  c.pixels_per_metre = 20;
  c.margin_m = 0;
  const TopDownMap map = r.render_top_down(c);
  // Scene bounds: the floor, x and z in [-5, 5] -> 200 x 200 px, origin (-5, -5).
  ASSERT_EQ(map.frame.width, 200);
  ASSERT_EQ(map.frame.height, 200);
  EXPECT_FLOAT_EQ(map.origin.x(), -5.0f);
  EXPECT_FLOAT_EQ(map.origin.y(), -5.0f);
  const Eigen::Vector2f p = map.pixel_of(1.0f, 2.0f);  // (120, 140)
  EXPECT_EQ(map.frame.instance_at(int(p.x()), int(p.y())), 0);
  // Unmirrored: the box is at +x (right) and +z (down), not at the mirror image.
  EXPECT_EQ(map.frame.instance_at(200 - int(p.x()), int(p.y())), kInstanceArchitecture);
  EXPECT_EQ(map.frame.instance_at(int(p.x()), 200 - int(p.y())), kInstanceArchitecture);
  // Depth below the cut (2 m): the box top at 1 m, the floor at 0.
  EXPECT_NEAR(map.frame.depth_at(int(p.x()), int(p.y())), 1.0f, 0.01f);
  EXPECT_NEAR(map.frame.depth_at(10, 10), 2.0f, 0.01f);
  // First-person frames still work after the size change.
  EXPECT_EQ(r.render(origin_pose(), ProtocolConfig{}).width, 64);
  // A region frames that box instead: x in [0, 2], z in [1, 3] -> 40 x 40 px
  // with the box's pixel at the same world point.
  c.region = Eigen::AlignedBox2f(Eigen::Vector2f(0, 1), Eigen::Vector2f(2, 3));
  const TopDownMap part = r.render_top_down(c);
  ASSERT_EQ(part.frame.width, 40);
  ASSERT_EQ(part.frame.height, 40);
  EXPECT_FLOAT_EQ(part.origin.x(), 0.0f);
  EXPECT_FLOAT_EQ(part.origin.y(), 1.0f);
  const Eigen::Vector2f q = part.pixel_of(1.0f, 2.0f);  // (20, 20)
  EXPECT_EQ(part.frame.instance_at(int(q.x()), int(q.y())), 0);
  EXPECT_EQ(part.frame.instance_at(2, 2), kInstanceArchitecture);  // (0.1, 1.1): floor
}

TEST(Renderer, PixelRayFollowsTheConvention) {
  const CameraFrame cam = camera_frame(AgentPose{}, ProtocolConfig{});
  // Top-left pixel of a 2 x 2 image at 90 deg: (x, y) = (-0.5, 0.5).
  const Eigen::Vector3f ray = pixel_ray(cam, 90.0f, 2, 2, 0, 0);
  const Eigen::Vector3f expected = (cam.forward - 0.5f * cam.right + 0.5f * cam.up).normalized();
  EXPECT_LT((ray - expected).norm(), 1e-6f);
}

TEST(Renderer, RejectsBadSizes) {
  const Scene scene = make_box_scene({0, 1, 1}, {0.1f, 0.1f, 0.1f});
  auto r = Renderer::create(scene, config(0));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("image size"), std::string::npos);
}

}  // namespace
}  // namespace datnav
