// The top-down map of the hand room (hand_room.h): the reachable positions
// as green dots, the objects' boxes in their colours, labels, and errors.
#include "datnav/pictures/top_down_map.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "datnav/nav/world.h"
#include "hand_room.h"

namespace datnav {
namespace {

std::unique_ptr<World> hand_world() {
  auto w = make_world(testing::make_hand_room());
  EXPECT_TRUE(w) << w.error().message;
  return std::move(w).value();
}

struct Pixel {
  int x, y;
};
Pixel pixel_of(const TopDownPicture& map, float x, float z) {
  return {int(std::lround((x - map.origin_x) / map.metres_per_pixel)),
          int(std::lround((z - map.origin_z) / map.metres_per_pixel))};
}

class TopDownMapTest : public ::testing::Test {
 protected:
  void SetUp() override { setenv("LP_NUM_THREADS", "1", 0); }
};

TEST_F(TopDownMapTest, DotsOnEveryReachablePositionAndTheBoxesInTheirColours) {
  auto world = hand_world();
  ASSERT_EQ(world->graph.position_count(), 213);  // hand_room.h, counted by hand
  TopDownPictureConfig config;
  config.device = "cpu";
  auto map = draw_top_down_map(*world, config);
  ASSERT_TRUE(map) << map.error().message;
  const Picture& p = map->picture;
  EXPECT_NEAR(map->metres_per_pixel, 1.0f / 50, 1e-4f);
  // The 4 m room at 50 px/m, the margin aside.
  EXPECT_GE(p.width, 200);
  EXPECT_GE(p.height, 200);
  ASSERT_EQ(p.rgb.size(), std::size_t(p.width) * p.height * 3);
  const std::array<std::uint8_t, 3> green{60, 200, 60};
  for (int i = 0; i < world->graph.position_count(); ++i) {
    const GridPosition& g = world->graph.position(i);
    const Pixel at = pixel_of(*map, g.ix * 0.25f, g.iz * 0.25f);
    ASSERT_EQ(p.at(at.x, at.y), green) << "position " << g.ix << ", " << g.iz;
  }
  // Under the shelf (2, 2) nothing is reachable: no dot there.
  const Pixel shelf = pixel_of(*map, 2.0f, 2.0f);
  EXPECT_NE(p.at(shelf.x, shelf.y), green);
  // Box corners: the garbage can (a target) orange, drawn over the shelf's
  // edge it shares; the shelf (not a target) blue.
  const std::array<std::uint8_t, 3> orange{255, 140, 0}, blue{40, 120, 255};
  const Pixel can = pixel_of(*map, 1.85f, 2.25f);
  EXPECT_EQ(p.at(can.x, can.y), orange);
  const Pixel shelf_corner = pixel_of(*map, 1.75f, 1.75f);
  EXPECT_EQ(p.at(shelf_corner.x, shelf_corner.y), blue);

  // Without labels only the targets' names go.
  config.labels = false;
  auto bare = draw_top_down_map(*world, config);
  ASSERT_TRUE(bare) << bare.error().message;
  ASSERT_EQ(bare->picture.rgb.size(), p.rgb.size());
  EXPECT_NE(bare->picture.rgb, p.rgb);
  EXPECT_EQ(bare->picture.at(can.x, can.y), orange);
  EXPECT_EQ(bare->picture.at(shelf_corner.x, shelf_corner.y), blue);
}

TEST_F(TopDownMapTest, ANonexistentEglDeviceIsAnError) {
  auto world = hand_world();
  TopDownPictureConfig config;
  config.device = "cuda:99";
  auto map = draw_top_down_map(*world, config);
  ASSERT_FALSE(map);
  EXPECT_FALSE(map.error().message.empty());
}

}  // namespace
}  // namespace datnav
