// Renderer throughput on llvmpipe: frames per second at 128, 224 and 300 px,
// triangles drawn per frame, one renderer on one core and two renderers on two
// cores, against a bare GL loop (one draw of the same triangles, no materials).
//
// LP_NUM_THREADS=1 is set before the first context (unless already set), so
// every llvmpipe renderer has one rasteriser thread besides the thread that
// calls it. LP_NUM_THREADS=0 rasterises in the calling thread: exactly one
// core per renderer (on this 2-core VM the faster setting, see docs/rendering.md).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <vector>

#include "datnav/scenes/primitive_room.h"
#include "datnav/scenes/sh3d_catalog.h"
#include "datnav/sim/mesh_import.h"
#include "datnav/sim/renderer.h"

namespace datnav {
namespace {

// Places `imported` as an object standing on the floor at (x, z).
void place(Scene& scene, ImportedModel imported, const std::string& id, const std::string& category,
           float x, float z) {
  const float base = imported.model.bounds.min().y();
  const int model = add_model(scene, std::move(imported.model), std::move(imported.materials),
                              std::move(imported.textures));
  SceneObject o;
  o.id = id;
  o.category = category;
  o.model = model;
  o.transform = Eigen::Translation3f(x, -base, z) * Eigen::Affine3f::Identity();
  scene.objects.push_back(o);
}

// The default 6 x 6 m furnished room, plus real textured meshes: the ReplicaCAD
// chair and kitchen counter from ../shared/assets and, when the Debian package
// sweethome3d-furniture is installed, the first 12 Sweet Home 3D models under
// 1.2 m of the Scopia catalogue along the north and south walls.
Scene make_bench_room() {
  Scene scene = scenes::make_primitive_room();
  const std::string assets = std::string(DATNAV_SHARED_DIR) + "/assets/";
  if (auto chair = import_mesh(assets + "chair.glb", {})) {
    place(scene, *chair, "Chair_1", "Chair", 1.2f, 4.4f);
    place(scene, std::move(*chair), "Chair_2", "Chair", 1.2f, 1.6f);
  }
  if (auto counter = import_mesh(assets + "kitchen_counter.glb", {}))
    place(scene, std::move(*counter), "Shelf_1", "Shelf", 3.0f, 5.6f);
  const std::string archive = std::string(scenes::kSh3dFurnitureDir) + "/Scopia.sh3f";
  if (auto catalog = scenes::read_sh3d_catalog(archive)) {
    int placed = 0;
    for (const auto& entry : *catalog) {
      if (placed == 12) break;
      if (entry.size_m().maxCoeff() > 1.2f) continue;  // keep the room walkable
      auto model = import_mesh(entry.mesh_path(), entry.import_options());
      if (!model) continue;
      place(scene, std::move(*model), "Box_" + std::to_string(placed), "Box",
            0.6f + 0.9f * float(placed / 2), placed % 2 ? 5.6f : 0.5f);
      ++placed;
    }
  }
  scene.compute_bounds();
  return scene;
}

const Scene& bench_room() {
  static const Scene scene = make_bench_room();
  return scene;
}
const Scene& simple_room() {
  static const Scene scene = scenes::make_primitive_room();
  return scene;
}

// A pose looking across the room from near a corner.
CameraFrame bench_camera() {
  AgentPose pose;
  pose.ix = 4;  // x = 1.0 m
  pose.iz = 8;  // z = 2.0 m
  pose.rotation = 90;
  pose.horizon = 30;
  return camera_frame(pose, ProtocolConfig{});
}

// One renderer per (scene, size, thread), created on the thread that uses it.
Renderer& renderer_for(const Scene& scene, int size, int thread) {
  thread_local std::map<std::pair<const Scene*, int>, std::unique_ptr<Renderer>> cache;
  (void)thread;
  auto& slot = cache[{&scene, size}];
  if (!slot) {
    RenderConfig config;
    config.width = config.height = size;
    auto made = Renderer::create(scene, config);
    if (!made) {
      std::fprintf(stderr, "%s\n", made.error().message.c_str());
      std::exit(1);
    }
    slot = std::make_unique<Renderer>(std::move(*made));
  }
  return *slot;
}

void report(benchmark::State& state, Renderer& r) {
  state.counters["fps"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["triangles"] = double(r.stats().triangles);
  state.counters["scene_triangles"] = double(r.scene_triangles());
  state.counters["draws"] = double(r.stats().draw_calls);
}

void render_loop(benchmark::State& state, const Scene& scene, unsigned sensors) {
  Renderer& r = renderer_for(scene, int(state.range(0)), state.thread_index());
  const CameraFrame camera = bench_camera();
  for (auto _ : state) benchmark::DoNotOptimize(r.render(camera, 90.0f, sensors).width);
  report(state, r);
}

void BM_RenderAllSensors(benchmark::State& state) { render_loop(state, bench_room(), kSensorAll); }
void BM_RenderRgb(benchmark::State& state) { render_loop(state, bench_room(), kSensorRgb); }
void BM_RenderDefaultRoom(benchmark::State& state) {
  render_loop(state, simple_room(), kSensorAll);
}

// The reference: the triangles of the culled frame in one draw, constant
// colour, RGB read back.
void BM_BareLoop(benchmark::State& state) {
  Renderer& r = renderer_for(bench_room(), int(state.range(0)), state.thread_index());
  const CameraFrame camera = bench_camera();
  r.render(camera, 90.0f, kSensorRgb);
  for (auto _ : state) r.render_bare(camera, 90.0f);
  report(state, r);
}

// Renderer and bare loop alternating frame by frame, so that load from other
// processes hits both alike: medians of each and their ratio (1 = as fast as bare).
void BM_VersusBare(benchmark::State& state) {
  Renderer& r = renderer_for(bench_room(), int(state.range(0)), state.thread_index());
  const CameraFrame camera = bench_camera();
  const unsigned sensors = state.range(1) ? kSensorAll : kSensorRgb;
  std::vector<double> ours, bare;
  using Clock = std::chrono::steady_clock;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    r.render(camera, 90.0f, sensors);
    const auto t1 = Clock::now();
    r.render_bare(camera, 90.0f);
    const auto t2 = Clock::now();
    ours.push_back(std::chrono::duration<double>(t1 - t0).count());
    bare.push_back(std::chrono::duration<double>(t2 - t1).count());
  }
  auto median = [](std::vector<double>& v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const double m_ours = median(ours), m_bare = median(bare);
  r.render(camera, 90.0f, sensors);
  state.counters["fps"] = 1.0 / m_ours;
  state.counters["bare_fps"] = 1.0 / m_bare;
  state.counters["bare_over_ours"] = m_bare / m_ours;
  state.counters["triangles"] = double(r.stats().triangles);
}

BENCHMARK(BM_RenderAllSensors)->Arg(128)->Arg(224)->Arg(300)->UseRealTime();
BENCHMARK(BM_VersusBare)
    ->ArgsProduct({{128, 224, 300}, {0, 1}})
    ->ArgNames({"px", "all_sensors"})
    ->UseRealTime();
BENCHMARK(BM_RenderRgb)->Arg(128)->Arg(224)->Arg(300)->UseRealTime();
BENCHMARK(BM_BareLoop)->Arg(128)->Arg(224)->Arg(300)->UseRealTime();
BENCHMARK(BM_RenderDefaultRoom)->Arg(224)->UseRealTime();
// Two renderers on two threads. Google Benchmark reports the time per frame of
// both together (wall time / frames of both) and fps summed over them.
BENCHMARK(BM_RenderAllSensors)->Arg(128)->Arg(224)->Arg(300)->Threads(2)->UseRealTime();
BENCHMARK(BM_BareLoop)->Arg(224)->Threads(2)->UseRealTime();

}  // namespace
}  // namespace datnav

int main(int argc, char** argv) {
  setenv("LP_NUM_THREADS", "1", 0);  // before any EGL display is initialised
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
