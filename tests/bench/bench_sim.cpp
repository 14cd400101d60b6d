// Simulator-core benchmarks: one MoveAhead (floor ray + capsule sweep), one
// rotation, the flood fill + state graph of the 6 x 6 m furnished default room,
// and one BFS over it. Figures go into the issue notes.
#include <benchmark/benchmark.h>

#include "datnav/nav/world.h"
#include "datnav/scenes/primitive_room.h"

namespace datnav {
namespace {

std::unique_ptr<World> default_world() {
  auto world = make_world(scenes::make_primitive_room());
  if (!world) std::abort();
  return std::move(world).value();
}

void BM_MoveAhead(benchmark::State& state) {
  auto world = default_world();
  const ProtocolConfig& c = world->protocol;
  // Walk back and forth between (1.5, 1.5) and (1.5, 4.5): every step is a real sweep.
  AgentPose pose = world->graph.pose(world->graph.state_of(*parse_pose(*world, "1.5,1.5,0,0")));
  int blocked = 0;
  for (auto _ : state) {
    const StepResult r = step(world->physics, c, pose, Action::MoveAhead);
    if (!r.success) {
      ++blocked;
      pose.rotation = (pose.rotation + 180) % 360;
    }
    benchmark::DoNotOptimize(pose);
  }
  state.counters["blocked"] = blocked;
}
BENCHMARK(BM_MoveAhead);

void BM_MoveAheadBlocked(benchmark::State& state) {
  auto world = default_world();
  AgentPose pose = *parse_pose(*world, "0.25,1.0,270,0");  // facing the west wall, 0.25 m away
  for (auto _ : state) {
    AgentPose p = pose;
    benchmark::DoNotOptimize(step(world->physics, world->protocol, p, Action::MoveAhead));
  }
}
BENCHMARK(BM_MoveAheadBlocked);

void BM_Rotate(benchmark::State& state) {
  auto world = default_world();
  AgentPose pose = *parse_pose(*world, "3.0,1.5,0,0");
  for (auto _ : state) {
    benchmark::DoNotOptimize(step(world->physics, world->protocol, pose, Action::RotateRight));
  }
}
BENCHMARK(BM_Rotate);

void BM_FloodFillAndStateGraph(benchmark::State& state) {
  const Scene scene = scenes::make_primitive_room();
  auto physics = PhysicsWorld::build(scene, ProtocolConfig{}.body);
  int states = 0;
  for (auto _ : state) {
    auto graph = NavGraph::build(*physics, ProtocolConfig{}, scene.agent_start);
    states = graph->state_count();
    benchmark::DoNotOptimize(graph);
  }
  state.counters["states"] = states;
}
BENCHMARK(BM_FloodFillAndStateGraph)->Unit(benchmark::kMillisecond);

void BM_FloodFillNoStart(benchmark::State& state) {
  const Scene scene = scenes::make_primitive_room();
  auto physics = PhysicsWorld::build(scene, ProtocolConfig{}.body);
  for (auto _ : state) benchmark::DoNotOptimize(NavGraph::build(*physics, ProtocolConfig{}));
}
BENCHMARK(BM_FloodFillNoStart)->Unit(benchmark::kMillisecond);

void BM_Bfs(benchmark::State& state) {
  auto world = default_world();
  const auto goal = world->visibility.states_seeing(world->physics, world->graph, "Television");
  const int start = world->graph.state_of(*parse_pose(*world, "0.5,0.75,180,0"));
  int length = 0;
  for (auto _ : state) {
    const PathResult p = shortest_path(world->graph, start, goal);
    length = p.optimal_actions;
    benchmark::DoNotOptimize(p);
  }
  state.counters["L*"] = length;
}
BENCHMARK(BM_Bfs)->Unit(benchmark::kMicrosecond);

void BM_DistancesToGoal(benchmark::State& state) {
  auto world = default_world();
  const auto goal = world->visibility.states_seeing(world->physics, world->graph, "Television");
  for (auto _ : state) benchmark::DoNotOptimize(distances_to_goal(world->graph, goal));
}
BENCHMARK(BM_DistancesToGoal)->Unit(benchmark::kMicrosecond);

void BM_StatesSeeingCategory(benchmark::State& state) {
  auto world = default_world();
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        world->visibility.states_seeing(world->physics, world->graph, "Television"));
  }
}
BENCHMARK(BM_StatesSeeingCategory)->Unit(benchmark::kMillisecond);

void BM_OpenWorld(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(default_world());
}
BENCHMARK(BM_OpenWorld)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace datnav

BENCHMARK_MAIN();
