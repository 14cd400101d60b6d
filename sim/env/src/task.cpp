#include "datnav/env/task.h"

namespace datnav {

bool step_succeeded(const StepTruth& truth) { return truth.done && truth.target_visible; }

float step_reward(const TaskReward& reward, Action action, const StepTruth& truth) {
  float r = reward.step;
  if (action == Action::MoveAhead && truth.success_action) r += reward.move;
  if (step_succeeded(truth)) r += reward.success;
  return r;
}

}  // namespace datnav
