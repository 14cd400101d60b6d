// Shortest paths over an environment's state graph: the one rule every planner
// of datnav follows (the oracle agent in eval and videos, the training expert,
// the Python module's shortest_path, the state cache's optimal actions):
// fewest actions, Done excluded, ties broken by kAllActions order.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "datnav/env/environment.h"

namespace datnav {

// Fewest actions (Done excluded) from every state of `env` to the goal set
// (goal[s] != 0), by reverse BFS over next_state(); -1 where the goal cannot
// be reached.
std::vector<int> distances_to_goal(const EnvironmentInterface& env,
                                   const std::vector<std::uint8_t>& goal);

// The first action of a shortest path from `state` given the goal's
// distances_to_goal(): Done at a goal state, else the first action in
// kAllActions order whose successor is one action closer; nullopt where the
// goal cannot be reached from `state` (or it is not a state of `env`).
std::optional<Action> shortest_path_action(const EnvironmentInterface& env,
                                           const std::vector<int>& distance, int state);

// The whole path from `state`: its actions, ending with Done; empty where the
// goal cannot be reached.
std::vector<Action> shortest_path_actions(const EnvironmentInterface& env,
                                          const std::vector<int>& distance, int state);

}  // namespace datnav
