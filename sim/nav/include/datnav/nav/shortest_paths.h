// The one shortest-path rule of datnav, over any state graph given by a
// next(state, action) function: the reverse breadth-first search behind both
// distances_to_goal()s (nav_graph.h over a NavGraph, planning.h over an
// EnvironmentInterface) and the first action of a shortest path (planning.h,
// the state cache's optimal actions); internal to datnav_sim.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <utility>
#include <vector>

#include "datnav/nav/motion.h"

namespace datnav::detail {

// Fewest actions (Done excluded) from each of `states` states to the goal set
// (goal[s] != 0; states past goal's end are not goals), following
// next(state, action); -1 where no goal can be reached.
template <typename Next>
std::vector<int> reverse_bfs_distances(int states, Next&& next,
                                       const std::vector<std::uint8_t>& goal) {
  // Predecessors of every state in compressed rows (an action whose successor
  // is the state itself is skipped).
  std::vector<int> start(static_cast<std::size_t>(states) + 1, 0);
  std::vector<std::pair<int, int>> pairs;  // (successor, state)
  pairs.reserve(static_cast<std::size_t>(states) * (kNumActions - 1));
  for (int s = 0; s < states; ++s) {
    for (Action a : kAllActions) {
      if (a == Action::Done) continue;
      const int t = next(s, a);
      if (t != s) pairs.emplace_back(t, s);
    }
  }
  for (const auto& [t, s] : pairs) ++start[static_cast<std::size_t>(t) + 1];
  for (int i = 0; i < states; ++i) start[i + 1] += start[i];
  std::vector<int> predecessors(pairs.size());
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (const auto& [t, s] : pairs) predecessors[static_cast<std::size_t>(fill[t]++)] = s;
  std::vector<int> distance(static_cast<std::size_t>(states), -1);
  std::deque<int> queue;
  for (int s = 0; s < states && s < static_cast<int>(goal.size()); ++s) {
    if (goal[static_cast<std::size_t>(s)]) {
      distance[static_cast<std::size_t>(s)] = 0;
      queue.push_back(s);
    }
  }
  while (!queue.empty()) {
    const int t = queue.front();
    queue.pop_front();
    for (int k = start[t]; k < start[t + 1]; ++k) {
      const int s = predecessors[static_cast<std::size_t>(k)];
      if (distance[static_cast<std::size_t>(s)] < 0) {
        distance[static_cast<std::size_t>(s)] = distance[static_cast<std::size_t>(t)] + 1;
        queue.push_back(s);
      }
    }
  }
  return distance;
}

// The first action of a shortest path from `state` to the goal whose distances
// (reverse_bfs_distances) are `distance`: Done at a goal state, else the first
// action in kAllActions order (Done excluded) whose successor is one action
// closer; nullopt where the goal cannot be reached (or `state` is not a state).
template <typename Next>
std::optional<Action> first_shortest_path_action(Next&& next, const std::vector<int>& distance,
                                                 int state) {
  if (state < 0 || state >= static_cast<int>(distance.size())) return std::nullopt;
  const int d = distance[static_cast<std::size_t>(state)];
  if (d < 0) return std::nullopt;
  if (d == 0) return Action::Done;
  for (Action a : kAllActions) {
    if (a == Action::Done) continue;
    const int t = next(state, a);
    if (t != state && distance[static_cast<std::size_t>(t)] == d - 1) return a;
  }
  return std::nullopt;  // not reached for distances of this graph
}

}  // namespace datnav::detail
