#include "datnav/nav/motion.h"

#include <gtest/gtest.h>

#include "datnav/nav/physics.h"
#include "hand_room.h"

namespace datnav {
namespace {

using testing::at;

class Motion : public ::testing::Test {
 protected:
  void SetUp() override {
    auto built = PhysicsWorld::build(scene_, config_.body);
    ASSERT_TRUE(built.ok());
    world_ = std::make_unique<PhysicsWorld>(std::move(built).value());
  }
  Scene scene_ = testing::make_hand_room();
  ProtocolConfig config_;
  std::unique_ptr<PhysicsWorld> world_;
};

TEST(MotionBasics, NamesKeysAndHeadings) {
  EXPECT_EQ(action_name(Action::RotateRight), "RotateRight");
  EXPECT_EQ(parse_action("LookDown"), Action::LookDown);
  EXPECT_FALSE(parse_action("Jump").has_value());
  const ProtocolConfig c;
  EXPECT_EQ(state_key(at(1.25f, -0.5f, 90, 30), c), "1.25|-0.50|90|30");
  EXPECT_EQ(state_key(at(0, 0, 0), c), "0.00|0.00|0|0");
  EXPECT_EQ(heading_step(0), Eigen::Vector2i(0, 1));   // +z
  EXPECT_EQ(heading_step(90), Eigen::Vector2i(1, 0));  // +x
  EXPECT_EQ(heading_step(45), Eigen::Vector2i(1, 1));
  EXPECT_EQ(heading_step(315), Eigen::Vector2i(-1, 1));
  EXPECT_EQ(heading_step(30), Eigen::Vector2i(0, 0));
}

TEST_F(Motion, MoveAheadIntoAWallIsRefusedAndThePoseKept) {
  AgentPose pose = at(0.25f, 1.0f, 270);  // facing -x, the west wall 0.25 m away
  const AgentPose before = pose;
  const StepResult r = step(*world_, config_, pose, Action::MoveAhead);
  EXPECT_FALSE(r.success);
  EXPECT_TRUE(r.collided);
  EXPECT_EQ(pose, before);
  EXPECT_FLOAT_EQ(pose.floor_y, before.floor_y);
}

TEST_F(Motion, StraightAndDiagonalMoves) {
  AgentPose pose = at(1.0f, 1.0f, 0);
  EXPECT_TRUE(step(*world_, config_, pose, Action::MoveAhead).success);
  EXPECT_EQ(pose, at(1.0f, 1.25f, 0));
  pose = at(0.5f, 0.5f, 45);
  EXPECT_TRUE(step(*world_, config_, pose, Action::MoveAhead).success);
  EXPECT_EQ(pose, at(0.75f, 0.75f, 45));  // 0.25 m in both x and z
  EXPECT_NEAR(pose.floor_y, 0.0f, 1e-5f);
  pose = at(1.0f, 1.0f, 225);
  EXPECT_TRUE(step(*world_, config_, pose, Action::MoveAhead).success);
  EXPECT_EQ(pose, at(0.75f, 0.75f, 225));
}

TEST_F(Motion, DiagonalThatClipsACornerIsBlocked) {
  // (2.25, 1.5) -> (2.5, 1.75): both cells are free (0.25 m from the box), but
  // the segment passes the box corner (2.25, 1.75) at 0.177 m < 0.2 m.
  ASSERT_TRUE(world_->capsule_fits({2.25f, 0, 1.5f}));
  ASSERT_TRUE(world_->capsule_fits({2.5f, 0, 1.75f}));
  AgentPose pose = at(2.25f, 1.5f, 45);
  const StepResult r = step(*world_, config_, pose, Action::MoveAhead);
  EXPECT_TRUE(r.collided);
  EXPECT_EQ(pose, at(2.25f, 1.5f, 45));
  // The same corner passed at 0.354 m is fine: (2.5, 1.5) -> (2.75, 1.75).
  pose = at(2.5f, 1.5f, 45);
  EXPECT_TRUE(step(*world_, config_, pose, Action::MoveAhead).success);
}

TEST_F(Motion, RotationWrapsAndHorizonClamps) {
  AgentPose pose = at(1.0f, 1.0f, 0);
  EXPECT_TRUE(step(*world_, config_, pose, Action::RotateRight).success);
  EXPECT_EQ(pose.rotation, 315);
  EXPECT_TRUE(step(*world_, config_, pose, Action::RotateLeft).success);
  EXPECT_EQ(pose.rotation, 0);
  for (int i = 0; i < 8; ++i) step(*world_, config_, pose, Action::RotateLeft);
  EXPECT_EQ(pose.rotation, 0);
  EXPECT_FALSE(step(*world_, config_, pose, Action::LookUp).success);  // already level
  EXPECT_EQ(pose.horizon, 0);
  EXPECT_TRUE(step(*world_, config_, pose, Action::LookDown).success);
  EXPECT_EQ(pose.horizon, 30);
  EXPECT_FALSE(step(*world_, config_, pose, Action::LookDown).success);  // clamped at 30
  EXPECT_EQ(pose.horizon, 30);
  const StepResult done = step(*world_, config_, pose, Action::Done);
  EXPECT_TRUE(done.done);
  EXPECT_TRUE(done.success);
}

TEST_F(Motion, CameraIsAtEyeHeight) {
  AgentPose pose = at(1.0f, 2.0f, 0);
  EXPECT_TRUE(camera_position(pose, config_).isApprox(Eigen::Vector3f(1.0f, 1.5f, 2.0f)));
}

}  // namespace
}  // namespace datnav
