// The C++ side of python/tests/test_env.py: one episode of an episode file
// driven through the C++ environment directly (no Python), each observation
// and its truth written as raw bytes, so that the test can compare them with
// what datnav.Env gives for the same episode.
//
// usage: datnav_env_reference SCENE_OR_CACHE SIZE SEED EPISODES EPISODE_ID ACTIONS OUT
//   ACTIONS: comma-separated action indices. OUT, per observation (the reset's,
//   then one per action): rgb (SIZE*SIZE*3 uint8; absent for a cache without
//   images), detections (22 x 5 float32: confidence, x0, y0, x1, y1), pose
//   (4 float32: x, z, rotation, horizon), truth (5 uint8: target_visible,
//   detector_sees, collided, success_action, done).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "datnav/env/cached_environment.h"
#include "datnav/env/environment.h"
#include "datnav/eval/episodes.h"
#include "datnav/eval/runner.h"

using namespace datnav;

int main(int argc, char** argv) {
  if (argc != 8) {
    std::cerr << "usage: datnav_env_reference SCENE_OR_CACHE SIZE SEED EPISODES EPISODE_ID "
                 "ACTIONS OUT\n";
    return 2;
  }
  const std::string path = argv[1];
  const int size = std::stoi(argv[2]);
  const std::uint64_t seed = std::stoull(argv[3]);
  EnvironmentConfig config;
  config.render_config.set_image_size(size);
  config.detector.seed = seed;
  const bool cached = std::filesystem::exists(std::filesystem::path(path) / "cache.json");
  auto env = cached ? open_cached_environment(path, config)
                    : open_live_environment(path, WorldOptions{}, config);
  auto episodes = read_episodes(argv[4]);
  if (!env || !episodes) {
    std::cerr << (env ? episodes.error().message : env.error().message) << "\n";
    return 1;
  }
  const Episode* episode = nullptr;
  for (const auto& e : *episodes)
    if (e.episode_id == argv[5]) episode = &e;
  if (!episode) {
    std::cerr << argv[5] << ": no such episode\n";
    return 1;
  }
  EnvironmentInterface& e = **env;
  std::ofstream out(argv[7], std::ios::binary);
  auto write = [&](const Observation& o) {
    if (o.rgb) out.write(reinterpret_cast<const char*>(o.rgb->data()), o.rgb->size());
    for (const Detection& d : o.detections) {
      const float row[5] = {d.confidence, d.box[0], d.box[1], d.box[2], d.box[3]};
      out.write(reinterpret_cast<const char*>(row), sizeof row);
    }
    const float pose[4] = {o.pose.x, o.pose.z, float(o.pose.rotation), float(o.pose.horizon)};
    out.write(reinterpret_cast<const char*>(pose), sizeof pose);
    const StepTruth& t = e.truth();
    const unsigned char truth[5] = {t.target_visible, t.detector_sees, t.collided, t.success_action,
                                    t.done};
    out.write(reinterpret_cast<const char*>(truth), sizeof truth);
  };
  AgentPose grid = episode->start;  // the file stores metres
  grid.ix = static_cast<int>(std::lround(episode->start_x / e.protocol().grid_size));
  grid.iz = static_cast<int>(std::lround(episode->start_z / e.protocol().grid_size));
  if (e.state_index(grid) < 0) {
    std::cerr << episode->episode_id << ": start is not a state\n";
    return 1;
  }
  const AgentPose start = e.state_pose(e.state_index(grid));
  write(e.reset(start, *target_category_index(episode->object_category),
                episode_frame_key(seed, episode->episode_id)));
  std::stringstream actions(argv[6]);
  for (std::string a; std::getline(actions, a, ',');)
    write(e.step(static_cast<Action>(std::stoi(a))));
  return out ? 0 : 1;
}
