// The ground-truth planner handed to privileged agents (the oracle), in
// eval's episodes and in the pictures' videos alike.
#pragma once

#include <vector>

#include "datnav/agent/agent.h"
#include "datnav/env/planning.h"

namespace datnav {

// best_action(): the first action of a shortest path from the environment's
// current state (planning.h), Done at the goal and where it cannot be reached.
class ShortestPathPlanner final : public PrivilegedView {
 public:
  // `distance`: distances_to_goal() of the episode's goal; both must outlive
  // the planner.
  ShortestPathPlanner(const EnvironmentInterface& env, const std::vector<int>& distance)
      : env_(env), distance_(distance) {}
  Action best_action() const override {
    return shortest_path_action(env_, distance_, env_.state()).value_or(Action::Done);
  }

 private:
  const EnvironmentInterface& env_;
  const std::vector<int>& distance_;
};

}  // namespace datnav
