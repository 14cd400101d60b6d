// Cached-environment benchmarks: steps per second of the table-lookup
// environment (no images: the training / blind-evaluation case; with the
// detector's rows and noise re-applied), against the live environment's step,
// on the furnished 6 x 6 m default room. Figures go into docs/offline.md.
#include <benchmark/benchmark.h>

#include <malloc.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <vector>

#include "datnav/base/random.h"
#include "datnav/env/cached_environment.h"
#include "datnav/nav/world.h"
#include "datnav/scenes/primitive_room.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;

// The default room's cache, written once per process (rendered at 64 px so the
// detector rows exist; no images unless asked for).
const std::string& cache_dir(bool images) {
  static std::string dirs[2];
  std::string& dir = dirs[images];
  if (dir.empty()) {
    dir = (fs::temp_directory_path() /
           ("datnav_bench_cache_" + std::to_string(getpid()) + (images ? "_images" : "")))
              .string();
    auto world = make_world(scenes::make_primitive_room());
    if (!world) std::abort();
    StateCacheConfig config;
    config.render_size = 64;
    config.image_size = images ? 64 : 0;
    config.egl.device = "cpu";
    if (!write_state_cache(**world, dir, {"default", "living_room", "test", 22}, config))
      std::abort();
  }
  return dir;
}

struct Cleanup {
  ~Cleanup() {
    for (bool images : {false, true}) {
      std::error_code ec;
      fs::remove_all(fs::temp_directory_path() / ("datnav_bench_cache_" + std::to_string(getpid()) +
                                                  (images ? "_images" : "")),
                     ec);
    }
  }
} cleanup;

// Episodes of 100 random actions (Done excluded), reset between them.
void run_steps(benchmark::State& state, EnvironmentInterface& env) {
  const int target = *target_category_index("Television");
  std::uint64_t k = 0;
  int steps = 0;
  env.reset(env.state_pose(0), target, 0);
  for (auto _ : state) {
    const Action a = static_cast<Action>(splitmix64(++k) % 5);
    benchmark::DoNotOptimize(env.step(a));
    benchmark::DoNotOptimize(env.truth().target_visible);
    if (++steps == 100) {
      steps = 0;
      env.reset(env.state_pose(int(splitmix64(k) % env.state_count())), target, k);
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["steps/s"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_CachedStepBlind(benchmark::State& state) {
  EnvironmentConfig config;
  config.render = false;
  auto env = open_cached_environment(cache_dir(false), config);
  if (!env) std::abort();
  run_steps(state, **env);
}
BENCHMARK(BM_CachedStepBlind);

void BM_CachedStepDetectionsNoisy(benchmark::State& state) {
  EnvironmentConfig config;
  config.render_config.set_image_size(64);
  config.detector.box_jitter = 0.05f;
  config.detector.confidence_noise = 0.05f;
  config.detector.miss_rate = 0.1f;
  config.detector.false_positive_rate = 0.05f;
  auto env = open_cached_environment(cache_dir(false), config);
  if (!env) std::abort();
  run_steps(state, **env);
}
BENCHMARK(BM_CachedStepDetectionsNoisy);

void BM_CachedStepWithImages(benchmark::State& state) {
  EnvironmentConfig config;
  config.render_config.set_image_size(64);
  auto env = open_cached_environment(cache_dir(true), config);
  if (!env) std::abort();
  run_steps(state, **env);
}
BENCHMARK(BM_CachedStepWithImages);

// Eight environments on one scene, as eight training slots open them: each
// copying the cache read once (`copied`, make_cached_environment(const
// StateCache&)) or all sharing it (make_cached_environment(shared_ptr)). The
// counters give the time to open the eight and the heap each one adds.
void open_eight(benchmark::State& state, bool shared) {
  EnvironmentConfig config;
  config.render_config.set_image_size(64);
  auto read = read_state_cache(cache_dir(false));
  if (!read) std::abort();
  auto cache = std::make_shared<const StateCache>(std::move(read).value());
  double heap = 0;
  for (auto _ : state) {
    const auto in_use = [] {  // heap bytes in use, large (mmapped) blocks included
      const struct mallinfo2 m = mallinfo2();
      return double(m.uordblks) + double(m.hblkhd);
    };
    const double before = in_use();
    std::vector<std::unique_ptr<EnvironmentInterface>> envs;
    for (int i = 0; i < 8; ++i) {
      auto env =
          shared ? make_cached_environment(cache, config) : make_cached_environment(*cache, config);
      if (!env) std::abort();
      envs.push_back(std::move(env).value());
    }
    heap = (in_use() - before) / 8;
    benchmark::DoNotOptimize(envs.data());
  }
  state.counters["heap_bytes/env"] = heap;
  state.counters["states"] = cache->state_count();
}
void BM_OpenEightEnvironmentsCopied(benchmark::State& state) { open_eight(state, false); }
BENCHMARK(BM_OpenEightEnvironmentsCopied);
void BM_OpenEightEnvironmentsShared(benchmark::State& state) { open_eight(state, true); }
BENCHMARK(BM_OpenEightEnvironmentsShared);

// Eight live environments on one scene (rendering at 64 px, the oracle
// detector): each on its own World (`separate`, what open_live_environment(path)
// gives) or all on one (`shared`, WorldShare). The World is built inside the
// measured region both ways; the counter is the heap each environment adds.
void open_eight_live(benchmark::State& state, bool shared) {
  EnvironmentConfig config;
  config.render_config.set_image_size(64);
  config.render_config.egl.device = "cpu";
  double heap = 0;
  for (auto _ : state) {
    const auto in_use = [] {
      const struct mallinfo2 m = mallinfo2();
      return double(m.uordblks) + double(m.hblkhd);
    };
    const double before = in_use();
    std::vector<std::unique_ptr<EnvironmentInterface>> envs;
    std::shared_ptr<const World> world;
    for (int i = 0; i < 8; ++i) {
      if (!world || !shared) {
        auto made = make_world(scenes::make_primitive_room());
        if (!made) std::abort();
        world = std::move(made).value();
      }
      auto env = open_live_environment(world, config);
      if (!env) std::abort();
      envs.push_back(std::move(env).value());
    }
    world.reset();
    heap = (in_use() - before) / 8;
    benchmark::DoNotOptimize(envs.data());
  }
  state.counters["heap_bytes/env"] = heap;
}
void BM_OpenEightLiveEnvironmentsSeparate(benchmark::State& state) {
  open_eight_live(state, false);
}
BENCHMARK(BM_OpenEightLiveEnvironmentsSeparate)->Unit(benchmark::kMillisecond);
void BM_OpenEightLiveEnvironmentsShared(benchmark::State& state) { open_eight_live(state, true); }
BENCHMARK(BM_OpenEightLiveEnvironmentsShared)->Unit(benchmark::kMillisecond);

void BM_LiveStepBlind(benchmark::State& state) {
  EnvironmentConfig config;
  config.render = false;
  WorldOptions options;
  auto world = make_world(scenes::make_primitive_room());
  if (!world) std::abort();
  auto env = Environment::create(std::move(world).value(), config);
  if (!env) std::abort();
  run_steps(state, *env);
}
BENCHMARK(BM_LiveStepBlind);

}  // namespace
}  // namespace datnav

BENCHMARK_MAIN();
