// Evaluation-runner scaling (issue 13): the same rendering run with 1 and 2
// workers and the fixed-length "walk" agent (never Done, so every episode runs
// to the step limit). Not run by ctest; the figures go into the issue notes.
//
//   LP_NUM_THREADS=1 build/tests/bench_runner
//
// reports, per worker count, wall seconds (the benchmark's real time), the
// process CPU seconds ("cpu_s": all workers together), the CPU seconds of the
// busiest worker thread and of all of them ("worker_cpu_max_s",
// "worker_cpu_sum_s": on a loaded machine, worker_cpu_sum_s of 1 worker over
// worker_cpu_max_s of N is the speed-up free cores would give), episodes per
// second and the number of environments the run built ("scenes_built").
// Environment variables (optional):
//   DATNAV_BENCH_SCENES, DATNAV_BENCH_EPISODES  a scene library and its episode
//       file (e.g. the 1000 test episodes); default: 4 built-in test-split
//       rooms with DATNAV_BENCH_PER_TYPE (default 40) episodes in all
//   DATNAV_BENCH_STEPS  step limit of every episode (default 50)
//   DATNAV_BENCH_SIZE   image side in pixels (default 128)
#include <benchmark/benchmark.h>

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "datnav/eval/episodes.h"
#include "datnav/eval/runner.h"
#include "datnav/scenes/primitive_room.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;

int env_int(const char* name, int fallback) {
  const char* text = std::getenv(name);
  return text && *text ? std::atoi(text) : fallback;
}

double process_cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + usage.ru_stime.tv_sec +
         1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
}

struct Inputs {
  std::string scenes, episodes;
  fs::path dir;
};

// The scene library and episode file of the run, written once per process.
const Inputs& inputs() {
  static const Inputs made = [] {
    Inputs in;
    in.dir = fs::temp_directory_path() / ("datnav_bench_runner_" + std::to_string(getpid()));
    fs::create_directories(in.dir);
    const char* scenes = std::getenv("DATNAV_BENCH_SCENES");
    const char* episodes = std::getenv("DATNAV_BENCH_EPISODES");
    if (scenes && episodes) {
      in.scenes = scenes;
      in.episodes = episodes;
      return in;
    }
    in.scenes = (in.dir / "scenes").string();
    // Four test-split rooms (floorplans 22, 24, 26, 28) of different sizes.
    const float sizes[4][2] = {{6, 6}, {5, 7}, {7, 5}, {6, 8}};
    for (int i = 0; i < 4; ++i) {
      scenes::PrimitiveRoomConfig room;
      room.width = sizes[i][0];
      room.depth = sizes[i][1];
      const std::string name = "living_room_" + std::to_string(22 + 2 * i);
      if (!scenes::write_scene_folder(scenes::make_primitive_room(room),
                                      (fs::path(in.scenes) / name).string()))
        std::abort();
    }
    auto entries = discover_scenes(in.scenes);
    if (!entries) std::abort();
    EpisodeGenConfig config;
    config.per_type = env_int("DATNAV_BENCH_PER_TYPE", 40);
    config.seed = 3;
    auto generated = generate_episodes(*entries, config);
    if (!generated) std::abort();
    in.episodes = (in.dir / "episodes.json.gz").string();
    if (!write_episodes(*generated, in.episodes, config)) std::abort();
    return in;
  }();
  return made;
}

void BM_RenderingRun(benchmark::State& state) {
  const Inputs& in = inputs();
  RunConfig config;
  config.scenes_dir = in.scenes;
  config.episodes_file = in.episodes;
  config.agent = "walk";
  config.workers = static_cast<int>(state.range(0));
  config.max_steps = env_int("DATNAV_BENCH_STEPS", 50);
  config.render = true;
  config.progress = nullptr;
  config.environment.render_config.set_image_size(env_int("DATNAV_BENCH_SIZE", 128));
  double cpu = 0;
  RunSummary last;
  for (auto _ : state) {
    config.out = (in.dir / ("results_" + std::to_string(config.workers) + ".jsonl")).string();
    fs::remove(config.out);
    const double before = process_cpu_seconds();
    auto summary = run_evaluation(config);
    cpu += process_cpu_seconds() - before;
    if (!summary) {
      state.SkipWithError(summary.error().message.c_str());
      return;
    }
    last = *summary;
  }
  state.counters["cpu_s"] = cpu / state.iterations();
  state.counters["episodes"] = last.finished;
  state.counters["steps"] = static_cast<double>(last.steps);
  state.counters["scenes_built"] = last.scenes_built;
  // Per worker thread: the busiest one bounds the wall time on free cores.
  double busiest = 0, total = 0;
  for (double seconds : last.worker_cpu_seconds) {
    busiest = std::max(busiest, seconds);
    total += seconds;
  }
  state.counters["worker_cpu_max_s"] = busiest;
  state.counters["worker_cpu_sum_s"] = total;
  state.counters["episodes_per_s"] =
      benchmark::Counter(last.finished * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderingRun)
    ->ArgName("workers")
    ->Arg(1)
    ->Arg(2)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);

}  // namespace
}  // namespace datnav

BENCHMARK_MAIN();
