#include "datnav/scenes/primitive_room.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "../sim/test_files.h"
#include "datnav/sim/categories.h"
#include "datnav/sim/scene_loader.h"
#include "datnav/sim/world.h"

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

TEST(PrimitiveRoom, UnwritableFolderIsAnError) {
  auto result =
      scenes::write_scene_folder(scenes::make_primitive_room(), "/proc/datnav_cannot_write_here");
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message.find("/proc/datnav_cannot_write_here"), std::string::npos);
}

}  // namespace
}  // namespace datnav
