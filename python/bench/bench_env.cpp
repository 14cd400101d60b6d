// The loop of python/bench/bench_env.py in C++: steps per second of one
// environment stepped with random actions (a fixed action sequence), reset to
// the same start whenever an episode ends, as the Python loop does.
//
// usage: bench_env_cpp SCENE_OR_CACHE SIZE RENDER(0|1) STEPS START_KEY TARGET
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include "datnav/agent/agent.h"
#include "datnav/base/categories.h"
#include "datnav/env/cached_environment.h"
#include "datnav/env/environment.h"

using namespace datnav;

int main(int argc, char** argv) {
  if (argc != 7) {
    std::cerr << "usage: bench_env_cpp SCENE_OR_CACHE SIZE RENDER STEPS START_KEY TARGET\n";
    return 2;
  }
  const std::string path = argv[1];
  EnvironmentConfig config;
  config.render_config.set_image_size(std::stoi(argv[2]));
  config.render = std::stoi(argv[3]) != 0;
  const long steps = std::stol(argv[4]);
  const bool cached = std::filesystem::exists(std::filesystem::path(path) / "cache.json");
  auto opened = cached ? open_cached_environment(path, config)
                       : open_live_environment(path, WorldOptions{}, config);
  if (!opened) {
    std::cerr << opened.error().message << "\n";
    return 1;
  }
  EnvironmentInterface& env = **opened;
  int state = -1;
  for (int s = 0; s < env.state_count(); ++s)
    if (state_key(env.state_pose(s), env.protocol()) == argv[5]) state = s;
  const auto target = target_category_index(argv[6]);
  if (state < 0 || !target) {
    std::cerr << "bad start or target\n";
    return 1;
  }
  const AgentPose start = env.state_pose(state);
  env.reset(start, *target, 0);
  int episode_steps = 0;
  long checksum = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (long i = 0; i < steps; ++i) {
    // Random actions without Done (episodes end at the 100-step limit).
    const auto a = static_cast<Action>(keyed_random(1, "bench", i) % (kNumActions - 1));
    const Observation& o = env.step(a);
    checksum += o.pose.rotation + env.truth().target_visible;
    if (++episode_steps >= 100) {
      env.reset(start, *target, i);
      episode_steps = 0;
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("{\"steps\": %ld, \"seconds\": %.4f, \"steps_per_s\": %.1f, \"checksum\": %ld}\n",
              steps, seconds, steps / seconds, checksum);
  return 0;
}
