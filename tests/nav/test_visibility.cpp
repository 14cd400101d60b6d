#include "datnav/nav/visibility.h"

#include <gtest/gtest.h>

#include "datnav/nav/world.h"
#include "hand_room.h"

namespace datnav {
namespace {

using testing::at;

class Visibility : public ::testing::Test {
 protected:
  void SetUp() override {
    auto world = make_world(testing::make_hand_room());
    ASSERT_TRUE(world.ok());
    world_ = std::move(world).value();
  }
  bool visible(float x, float z, int rotation, int horizon, int object) const {
    return world_->visibility.is_visible(world_->physics, at(x, z, rotation, horizon), object);
  }
  std::unique_ptr<World> world_;
  static constexpr int kBowl = 1;
  static constexpr int kCan = 2;
};

TEST(CameraFrame, RightHandedAndUnmirrored) {
  const ProtocolConfig c;
  const CameraFrame f = camera_frame(at(1, 1, 0, 0), c);
  EXPECT_TRUE(f.forward.isApprox(Eigen::Vector3f(0, 0, 1)));
  EXPECT_TRUE(f.right.isApprox(Eigen::Vector3f(-1, 0, 0)));
  EXPECT_TRUE(f.up.isApprox(Eigen::Vector3f(0, 1, 0)));
  EXPECT_NEAR(f.right.cross(f.up).dot(-f.forward), 1.0f,
              1e-6f);  // OpenGL: x right, y up, looking down -z
  // RotateRight subtracts yaw, which turns towards the camera's right.
  const CameraFrame turned = camera_frame(at(1, 1, 315, 0), c);
  EXPECT_GT(turned.forward.dot(f.right), 0.7f);
  // Looking down 30 degrees.
  const CameraFrame down = camera_frame(at(1, 1, 90, 30), c);
  EXPECT_TRUE(down.forward.isApprox(Eigen::Vector3f(std::cos(M_PI / 6), -0.5f, 0), 1e-5f));
}

// Cases worked out by hand in hand_room.h's geometry (camera at 1.5 m).
TEST_F(Visibility, BowlOnTheBox) {
  // From (2, 1.25) facing +z: bowl centre 0.45 m below and 0.75 m ahead, 31 deg
  // below the axis (inside the 45 deg half-field), 0.79 m to its front face.
  EXPECT_TRUE(visible(2.0f, 1.25f, 0, 0, kBowl));
  EXPECT_TRUE(visible(2.0f, 1.25f, 0, 30, kBowl));
  // From (2, 0.25): the nearest bowl point is 1.71 m away (> 1.5 m).
  EXPECT_FALSE(visible(2.0f, 0.25f, 0, 0, kBowl));
  // Facing away, and facing sideways (the bowl is at depth 0).
  EXPECT_FALSE(visible(2.0f, 1.25f, 180, 0, kBowl));
  EXPECT_FALSE(visible(2.0f, 1.25f, 90, 0, kBowl));
}

TEST_F(Visibility, CanBehindTheBox) {
  // From the front the 1 m box hides the 0.4 m can behind it.
  EXPECT_FALSE(visible(2.0f, 1.25f, 0, 30, kCan));
  // From behind at (2, 3) facing -z and looking down, its top and front face are
  // 56-72 deg below the horizontal (inside 30 + 45) and 1.2-1.4 m away.
  EXPECT_TRUE(visible(2.0f, 3.0f, 180, 30, kCan));
  // Looking level the field stops 45 deg below the horizontal: out of view.
  EXPECT_FALSE(visible(2.0f, 3.0f, 180, 0, kCan));
}

TEST_F(Visibility, StatesSeeingAgreeWithIsVisible) {
  const auto goal = world_->visibility.states_seeing(world_->physics, world_->graph, "Bowl");
  int seen = 0;
  for (int s = 0; s < world_->graph.state_count(); ++s) {
    const bool v = world_->visibility.is_visible(world_->physics, world_->graph.pose(s), kBowl);
    ASSERT_EQ(goal[s] != 0, v) << state_key(world_->graph.pose(s), world_->protocol);
    seen += v;
  }
  EXPECT_GT(seen, 0);
  EXPECT_LT(seen, world_->graph.state_count() / 2);
  const auto none = world_->visibility.states_seeing(world_->physics, world_->graph, "Toaster");
  EXPECT_EQ(std::count(none.begin(), none.end(), 1), 0);
  EXPECT_EQ(world_->visibility.samples(kBowl).size(), 49u);  // 48 surface points + the centre
}

}  // namespace
}  // namespace datnav
