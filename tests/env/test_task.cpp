#include "datnav/env/task.h"

#include <gtest/gtest.h>

namespace datnav {
namespace {

StepTruth truth(bool done, bool visible, bool moved) {
  StepTruth t;
  t.done = done;
  t.target_visible = visible;
  t.success_action = moved;
  return t;
}

TEST(Task, SuccessIsDoneWhileTheTargetIsVisible) {
  EXPECT_TRUE(step_succeeded(truth(true, true, true)));
  EXPECT_FALSE(step_succeeded(truth(true, false, true)));  // Done, target out of sight
  EXPECT_FALSE(step_succeeded(truth(false, true, true)));  // in sight, no Done
  EXPECT_FALSE(step_succeeded(truth(false, false, false)));
}

// The paper's reward, worked by hand: -0.01 a step, +0.01 for a MoveAhead
// that moved, +5 for a success.
TEST(Task, RewardsWorkedByHand) {
  const TaskReward r;
  EXPECT_FLOAT_EQ(r.success, 5.0f);
  EXPECT_FLOAT_EQ(r.step, -0.01f);
  EXPECT_FLOAT_EQ(r.move, 0.01f);
  EXPECT_EQ(step_reward(r, Action::MoveAhead, truth(false, false, true)), -0.01f + 0.01f);
  EXPECT_EQ(step_reward(r, Action::MoveAhead, truth(false, true, false)), -0.01f);   // blocked
  EXPECT_EQ(step_reward(r, Action::RotateLeft, truth(false, false, true)), -0.01f);  // turned
  EXPECT_EQ(step_reward(r, Action::Done, truth(true, true, true)), -0.01f + 5.0f);
  EXPECT_EQ(step_reward(r, Action::Done, truth(true, false, true)), -0.01f);
  // Another reward, each term on its own.
  const TaskReward other{10.0f, -1.0f, 0.5f};
  EXPECT_EQ(step_reward(other, Action::MoveAhead, truth(false, false, true)), -0.5f);
  EXPECT_EQ(step_reward(other, Action::Done, truth(true, true, true)), 9.0f);
  EXPECT_EQ(step_reward(other, Action::LookDown, truth(false, true, true)), -1.0f);
}

}  // namespace
}  // namespace datnav
