// The object-navigation task's scoring of one step: success and reward, the
// one definition behind eval's records, training's rewards, videos and the
// Python module (docs/design.md, section 3).
#pragma once

#include "datnav/env/environment.h"

namespace datnav {

// The training reward (the paper's A3C code's): every action costs `step`, a
// MoveAhead that moved earns `move`, and Done while the target is visible
// (a success) earns `success`. Unitless.
struct TaskReward {
  float success = 5.0f;
  float step = -0.01f;
  float move = 0.01f;
};

// Whether the step that produced `truth` ended the episode in success: the
// agent called Done while an instance of the target was visible.
bool step_succeeded(const StepTruth& truth);

// The reward of one step: `action` taken, `truth` the environment's after it;
// step + (move if a MoveAhead moved) + (success if step_succeeded), added in
// that order.
float step_reward(const TaskReward& reward, Action action, const StepTruth& truth);

}  // namespace datnav
