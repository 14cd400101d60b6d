#include "datnav/scenes/primitive_room.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "datnav/assets/scene_loader.h"
#include "datnav/base/categories.h"
#include "datnav/nav/world.h"
#include "datnav/render/renderer.h"
#include "datnav/scenes/asset_pack.h"
#include "datnav/scenes/sh3d_catalog.h"
#include "render_test_scene.h"
#include "test_files.h"

namespace datnav {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(PrimitiveRoom, HasEveryLivingRoomTargetAndEachIsVisible) {
  auto world = make_world(scenes::make_primitive_room());
  ASSERT_TRUE(world.ok()) << world.error().message;
  const SceneSummary s = summarize(**world);
  EXPECT_TRUE(s.missing_targets.empty());
  for (const auto& c : s.categories) {
    if (c.is_target) {
      EXPECT_GT(c.states_seeing, 0) << c.category;
    }
  }
  // 23 x 23 cells inside the walls minus the furniture footprints.
  EXPECT_GT(s.positions, 300);
  EXPECT_LT(s.positions, 23 * 23);
}

TEST(PrimitiveRoom, WithoutAStartTheRoomIsChosenNotItsRoof) {
  // The ceiling slab's top is a larger flat region (the whole 6.2 x 6.2 m) than
  // the furnished floor; the region with a ceiling above it must win.
  Scene scene = scenes::make_primitive_room();
  auto with_start = make_world(scene);
  scene.agent_start.reset();
  auto without = make_world(std::move(scene));
  ASSERT_TRUE(with_start.ok() && without.ok());
  EXPECT_EQ((*without)->graph.position_count(), (*with_start)->graph.position_count());
  EXPECT_NEAR((*without)->graph.position(0).floor_y, 0.0f, 1e-5f);
}

TEST(PrimitiveRoom, WrittenThroughAssimpAndLoadedBackIdentically) {
  const auto dir = testing::temp_folder();
  const Scene original = scenes::make_primitive_room();
  auto written = scenes::write_scene_folder(original, (dir / "room").string());
  ASSERT_TRUE(written.ok()) << written.error().message;
  auto loaded = load_scene((dir / "room").string());
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  ASSERT_EQ(loaded->objects.size(), original.objects.size());
  EXPECT_EQ(loaded->triangle_count(), original.triangle_count());
  EXPECT_TRUE(loaded->bounds.isApprox(original.bounds, 1e-4f));
  for (std::size_t i = 0; i < original.objects.size(); ++i) {
    EXPECT_EQ(loaded->objects[i].id, original.objects[i].id);
    EXPECT_EQ(loaded->objects[i].parent, original.objects[i].parent);
    EXPECT_TRUE(loaded->objects[i].world_bounds.isApprox(original.objects[i].world_bounds, 1e-4f))
        << original.objects[i].id;
    const Material& m =
        loaded->materials[loaded->models[loaded->objects[i].model].parts[0].material];
    const Material& o =
        original.materials[original.models[original.objects[i].model].parts[0].material];
    EXPECT_TRUE(m.base_color.isApprox(o.base_color, 1e-5f)) << original.objects[i].id;
  }
  // The same grid comes out of the loaded copy.
  auto a = make_world(original);
  auto b = make_world(std::move(loaded).value());
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ((*a)->graph.position_count(), (*b)->graph.position_count());
  // Deterministic: writing twice gives byte-identical files.
  auto again = scenes::write_scene_folder(original, (dir / "again").string());
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(slurp(dir / "room" / "scene.json"), slurp(dir / "again" / "scene.json"));
  for (const auto& f : std::filesystem::directory_iterator(dir / "room" / "meshes")) {
    EXPECT_EQ(slurp(f.path()), slurp(dir / "again" / "meshes" / f.path().filename())) << f.path();
  }
}

// A 2 x 2 m square at z = 2 facing the camera at (0, 1.5, 0) (yaw 0: forward
// +z, right -x), textured with four quadrants: red top-left, green top-right,
// blue bottom-left, white bottom-right as the camera sees it. uvs follow
// assimp's convention (v = 0 at the image's bottom row).
Scene quadrant_scene() {
  Scene scene;
  scene.name = "quadrants";
  Texture t;
  t.source = "quadrants";
  t.width = 64;
  t.height = 32;
  t.rgba.resize(64 * 32 * 4);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 64; ++x) {
      const bool right = x >= 32, bottom = y >= 16;
      const std::uint8_t r = (!right && !bottom) || (right && bottom) ? 255 : 0;
      const std::uint8_t g = right ? 255 : 0;
      const std::uint8_t b = bottom ? 255 : 0;
      std::uint8_t* px = &t.rgba[(y * 64 + x) * 4];
      px[0] = r, px[1] = g, px[2] = b, px[3] = 255;
    }
  }
  scene.textures.push_back(t);
  Material m;
  m.name = "quadrants";
  m.base_color = {1, 1, 1, 1};
  m.texture = 0;
  scene.materials.push_back(m);
  MeshPart part;
  part.material = 0;
  // Image left is world +x.
  part.positions = {{1, 0.5f, 2}, {-1, 0.5f, 2}, {-1, 2.5f, 2}, {1, 2.5f, 2}};
  part.normals.assign(4, Eigen::Vector3f(0, 0, -1));
  part.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  part.indices = {0, 2, 1, 0, 3, 2};
  Model model;
  model.source = "quadrants";
  model.parts.push_back(part);
  scene.models.push_back(model);
  scene.architecture.push_back({0, Eigen::Affine3f::Identity()});
  scene.compute_bounds();
  return scene;
}

// The channel of each quadrant's centre pixel that is brightest, as "rgbw".
std::string quadrant_colours(const Frame& f) {
  std::string out;
  for (const auto& [u, v] : {std::pair{112, 112}, {187, 112}, {112, 187}, {187, 187}}) {
    const std::uint8_t* px = &f.rgb[(std::size_t(v) * f.width + u) * 3];
    if (px[0] > 60 && px[1] > 60 && px[2] > 60) {
      out += 'w';
    } else {
      out += px[0] > px[1] && px[0] > px[2] ? 'r' : (px[1] > px[2] ? 'g' : 'b');
    }
  }
  return out;
}

TEST(PrimitiveRoom, TextureAndUvsSurviveTheGlbRoundTrip) {
  const auto dir = testing::temp_folder();
  const Scene original = quadrant_scene();
  auto written = scenes::write_scene_folder(original, (dir / "quad").string());
  ASSERT_TRUE(written.ok()) << written.error().message;
  auto loaded = load_scene((dir / "quad").string());
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  ASSERT_EQ(loaded->textures.size(), 1u);
  EXPECT_EQ(loaded->textures[0].width, 64);
  EXPECT_EQ(loaded->textures[0].height, 32);
  const MeshPart& part = loaded->models.at(0).parts.at(0);
  ASSERT_EQ(part.uvs.size(), part.positions.size());
  // Same (position, uv) pairs as written, whatever order the exporter used.
  for (std::size_t k = 0; k < part.positions.size(); ++k) {
    bool found = false;
    for (std::size_t j = 0; j < 4; ++j) {
      const MeshPart& o = original.models[0].parts[0];
      found = found || (o.positions[j].isApprox(part.positions[k], 1e-5f) &&
                        o.uvs[j].isApprox(part.uvs[k], 1e-5f));
    }
    EXPECT_TRUE(found) << k;
  }
  ASSERT_GE(loaded->materials.at(part.material).texture, 0);
  // 300 px at 90 deg: the square spans x in [-0.5, 0.5] tan units, i.e.
  // pixels 75..224; the quadrants' centres are at 112 and 187.
  RenderConfig config;
  DATNAV_RENDERER(before, original, config);
  EXPECT_EQ(quadrant_colours(before.render(AgentPose{}, ProtocolConfig{})), "rgbw");
  DATNAV_RENDERER(after, *loaded, config);
  EXPECT_EQ(quadrant_colours(after.render(AgentPose{}, ProtocolConfig{})), "rgbw");
}

// A Sweet Home 3D model in front of the camera, front towards it, with its
// textures (`textured`) and with them folded into mean colours (`folded`).
struct Sh3dView {
  Scene textured, folded;
  std::string source;
};
Sh3dView sh3d_view(const scenes::Asset& asset) {
  Sh3dView view;
  view.source = asset.source;
  const Eigen::Vector3f size = asset.size();
  for (bool fold : {false, true}) {
    ImportedModel m = asset.geometry;
    if (fold) scenes::fold_textures(m);
    Scene& s = fold ? view.folded : view.textured;
    s.name = "sh3d_model";
    const int model = add_model(s, std::move(m.model), m.materials, m.textures);
    SceneObject o;
    o.id = "Thing_0";
    o.category = asset.category;
    o.model = model;
    o.transform = Eigen::Translation3f(0, 1.5f - size.y() / 2, size.z() / 2 + size.maxCoeff()) *
                  Eigen::AngleAxisf(float(M_PI), Eigen::Vector3f::UnitY());
    s.objects.push_back(o);
    s.compute_bounds();
  }
  return view;
}

double mean_abs_difference(const Frame& a, const Frame& b, std::vector<bool>& mask, int& pixels) {
  double sum = 0;
  pixels = 0;
  for (std::size_t i = 0; i < a.instance.size(); ++i) {
    mask[i] = a.instance[i] == 0 && b.instance[i] == 0;
    if (!mask[i]) continue;
    ++pixels;
    for (int c = 0; c < 3; ++c) sum += std::abs(int(a.rgb[3 * i + c]) - int(b.rgb[3 * i + c]));
  }
  return pixels ? sum / (3.0 * pixels) : 0;
}

// A real Sweet Home 3D model written to a GLB and loaded back draws what
// the model with its own textures draws, not its mean colours. The model is
// the one whose texture shows most from the front (of variant 0 of every
// kind 0.15 to 1 m in every dimension: largest difference between its
// textured and folded renders).
TEST(PrimitiveRoom, Sh3dTexturedModelRendersItsTextureThroughTheGlb) {
  if (scenes::sh3d_archives().empty()) GTEST_SKIP() << "sweethome3d-furniture is not installed";
  auto pack = scenes::make_sh3d_pack(scenes::kSh3dFurnitureDir);
  ASSERT_TRUE(pack) << pack.error().message;
  RenderConfig config;
  std::optional<Sh3dView> view;
  double shown = 0;
  for (const auto& kind : scenes::asset_kinds()) {
    auto a = (*pack)->get(kind.name, 0);
    ASSERT_TRUE(a) << a.error().message;
    if ((*a)->geometry.textures.empty()) continue;
    if ((*a)->size().minCoeff() < 0.15f || (*a)->size().maxCoeff() > 1.0f) continue;
    Sh3dView candidate = sh3d_view(**a);
    DATNAV_RENDERER(textured, candidate.textured, config);
    DATNAV_RENDERER(folded, candidate.folded, config);
    std::vector<bool> mask(std::size_t(config.width) * config.height);
    int pixels = 0;
    const double d =
        mean_abs_difference(textured.render(AgentPose{}, ProtocolConfig{}),
                            folded.render(AgentPose{}, ProtocolConfig{}), mask, pixels);
    if (pixels > 2000 && d > shown) shown = d, view = std::move(candidate);
  }
  ASSERT_TRUE(view) << "no textured model in the sh3d pack";
  SCOPED_TRACE(view->source);
  const auto dir = testing::temp_folder();
  auto written = scenes::write_scene_folder(view->textured, (dir / "model").string());
  ASSERT_TRUE(written.ok()) << written.error().message;
  auto loaded = load_scene((dir / "model").string());
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  ASSERT_FALSE(loaded->textures.empty());
  for (const Texture& t : loaded->textures)
    EXPECT_LE(std::max(t.width, t.height), scenes::kMaxTextureSide) << t.source;
  DATNAV_RENDERER(reference, view->textured, config);
  const Frame expected = reference.render(AgentPose{}, ProtocolConfig{});
  DATNAV_RENDERER(round_trip, *loaded, config);
  const Frame got = round_trip.render(AgentPose{}, ProtocolConfig{});
  DATNAV_RENDERER(plain, view->folded, config);
  const Frame folded = plain.render(AgentPose{}, ProtocolConfig{});
  std::vector<bool> mask(got.instance.size());
  int pixels = 0;
  // The GLB's texture draws what the model's own texture draws, pixel for
  // pixel up to JPEG's rounding ...
  const double to_reference = mean_abs_difference(got, expected, mask, pixels);
  ASSERT_GT(pixels, 2000);
  EXPECT_LT(to_reference, 3.0) << pixels << " pixels";
  // ... and not the mean colours.
  const double to_folded = mean_abs_difference(got, folded, mask, pixels);
  EXPECT_GT(to_folded, 3 * to_reference + 4) << pixels << " pixels";
  std::cout << view->source << ": " << pixels << " pixels, mean |difference| " << to_reference
            << " to the model's own textures, " << to_folded << " to its mean colours\n";
}

TEST(PrimitiveRoom, UnwritableFolderIsAnError) {
  auto result =
      scenes::write_scene_folder(scenes::make_primitive_room(), "/proc/datnav_cannot_write_here");
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("/proc/datnav_cannot_write_here"), std::string::npos);
}

}  // namespace
}  // namespace datnav
