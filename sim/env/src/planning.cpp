#include "datnav/env/planning.h"

#include "datnav/nav/shortest_paths.h"

namespace datnav {

std::vector<int> distances_to_goal(const EnvironmentInterface& env,
                                   const std::vector<std::uint8_t>& goal) {
  return detail::reverse_bfs_distances(
      env.state_count(), [&env](int s, Action a) { return env.next_state(s, a); }, goal);
}

std::optional<Action> shortest_path_action(const EnvironmentInterface& env,
                                           const std::vector<int>& distance, int state) {
  return detail::first_shortest_path_action(
      [&env](int s, Action a) { return env.next_state(s, a); }, distance, state);
}

std::vector<Action> shortest_path_actions(const EnvironmentInterface& env,
                                          const std::vector<int>& distance, int state) {
  std::vector<Action> actions;
  while (const auto a = shortest_path_action(env, distance, state)) {
    actions.push_back(*a);
    if (*a == Action::Done) return actions;
    state = env.next_state(state, *a);
  }
  return {};  // unreachable
}

}  // namespace datnav
