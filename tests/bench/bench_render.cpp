// Renderer throughput on llvmpipe: frames per second at 128, 224 and 300 px,
// triangles drawn per frame, one renderer on one core and two renderers on two
// cores, against two bare GL loops over the same triangles (Renderer::render_bare):
// "bare" (one draw, constant colour, no materials, no textures) and "bare_tex"
// (one draw and one bind per texture, the texel as colour, no lighting).
//
// Own flags (before Google Benchmark's):
//   --scene PATH       time this scene (folder, scene.json or any mesh assimp
//                      reads) instead of the built-in bench room
//   --up y|z           up axis of a bare mesh (default y)
//   --pose x,z,rot,hor camera pose in --scene (default: the middle reachable
//                      position, facing +z, looking 30 degrees down)
//   --heap keep|glibc  keep: freed memory stays in the heap, as in every datnav
//                      process (datnav/base/heap.h; the default); glibc: the C
//                      library's defaults, which return it to the kernel
//   --no-textures      drop the scene's textures (materials keep their base
//                      colour): the renderer without texture lookups, which
//                      the bare loop does not do either
//   --cull-back-faces  RenderConfig::cull_back_faces on (off by default, as in
//                      every datnav command; the bare loops draw both sides)
//   --hash-frames N    instead of timing: render every Nth grid state of --scene
//                      (all headings, both horizons) at 128, 224 and 300 px with
//                      RGB only, depth only, instance only and all sensors, check
//                      that each buffer is the same whatever else was asked for,
//                      and print a hash of the bytes per size (the same hashes
//                      before and after a renderer change: the same images); with
//                      --cull-back-faces also count the frames and pixels that
//                      differ from the same frames with both sides drawn
// Every benchmark reports faults_per_500: minor page faults per 500 frames.
//
// LP_NUM_THREADS=1 is set before the first context (unless already set), so
// every llvmpipe renderer has one rasteriser thread besides the thread that
// calls it. LP_NUM_THREADS=0 rasterises in the calling thread: exactly one
// core per renderer (on this 2-core VM the faster setting, see docs/rendering.md).
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "datnav/assets/mesh_import.h"
#include "datnav/base/hash.h"
#include "datnav/base/heap.h"
#include "datnav/nav/world.h"
#include "datnav/render/renderer.h"
#include "datnav/scenes/primitive_room.h"
#include "datnav/scenes/sh3d_catalog.h"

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

struct Options {
  std::string scene;  // empty: the built-in bench room
  std::string up = "y";
  std::string pose;
  std::string heap = "keep";
  std::string hash_every;  // --hash-frames N
  bool no_textures = false;
  bool cull_back_faces = false;
};
Options& options() {
  static Options o;
  return o;
}

// The --scene world (loaded once), or null.
const World* user_world() {
  static const std::unique_ptr<World> world = []() -> std::unique_ptr<World> {
    if (options().scene.empty()) return nullptr;
    WorldOptions w;
    w.load.up = options().up == "z" ? UpAxis::Z : UpAxis::Y;
    auto opened = open_world(options().scene, w);
    if (!opened) {
      std::fprintf(stderr, "bench_render: %s\n", opened.error().message.c_str());
      std::exit(1);
    }
    return std::move(*opened);
  }();
  return world.get();
}

// The scene to time: --scene's or the built-in room, without textures with --no-textures.
const Scene& bench_room() {
  static const Scene scene = [] {
    const World* world = user_world();
    Scene s = world ? *world->scene : make_bench_room();
    if (options().no_textures) {
      for (Material& m : s.materials) m.texture = -1;
      s.textures.clear();
    }
    return s;
  }();
  return scene;
}
const Scene& simple_room() {
  static const Scene scene = scenes::make_primitive_room();
  return scene;
}

// A pose looking across the room from near a corner; in --scene, --pose or
// the middle reachable position.
CameraFrame bench_camera() {
  if (const World* world = user_world()) {
    AgentPose pose;
    if (!options().pose.empty()) {
      auto parsed = parse_pose(*world, options().pose);
      if (!parsed) {
        std::fprintf(stderr, "bench_render: --pose: %s\n", parsed.error().message.c_str());
        std::exit(1);
      }
      pose = *parsed;
    } else {
      const GridPosition& p = world->graph.position(world->graph.position_count() / 2);
      pose.ix = p.ix;
      pose.iz = p.iz;
      pose.floor_y = p.floor_y;
      pose.rotation = 0;
      pose.horizon = 30;
    }
    return camera_frame(pose, world->protocol);
  }
  AgentPose pose;
  pose.ix = 4;  // x = 1.0 m
  pose.iz = 8;  // z = 2.0 m
  pose.rotation = 90;
  pose.horizon = 30;
  return camera_frame(pose, ProtocolConfig{});
}

// One renderer per (scene, size, thread), created on the thread that uses it.
// face_culling: RenderConfig::cull_back_faces where --cull-back-faces asks for it.
Renderer& renderer_for(const Scene& scene, int size, int thread, bool time_stages = false,
                       bool face_culling = true) {
  thread_local std::map<std::tuple<const Scene*, int, bool, bool>, std::unique_ptr<Renderer>> cache;
  (void)thread;
  face_culling = face_culling && options().cull_back_faces;
  auto& slot = cache[{&scene, size, time_stages, face_culling}];
  if (!slot) {
    RenderConfig config;
    config.set_image_size(size);
    config.time_stages = time_stages;
    config.cull_back_faces = face_culling;
    auto made = Renderer::create(scene, config);
    if (!made) {
      std::fprintf(stderr, "%s\n", made.error().message.c_str());
      std::exit(1);
    }
    slot = std::make_unique<Renderer>(std::move(*made));
  }
  return *slot;
}

// FNV-1a 64 over a buffer's bytes (datnav/base/hash.h).
std::uint64_t fnv1a(std::uint64_t h, const void* data, std::size_t bytes) {
  return fnv1a64(std::string_view(static_cast<const char*>(data), bytes), h);
}

// --hash-frames: see the flags above. Returns the exit status.
int hash_frames(int every) {
  const World* world = user_world();
  if (!world) {
    std::fprintf(stderr, "bench_render: --hash-frames needs --scene\n");
    return 1;
  }
  int mismatches = 0;
  long culled_differ_frames = 0, culled_differ_pixels = 0;
  for (int size : {128, 224, 300}) {
    Renderer& r = renderer_for(bench_room(), size, 0);
    Renderer& both_sides = renderer_for(bench_room(), size, 0, false, false);
    std::uint64_t h_rgb = kFnvBasis, h_depth = h_rgb, h_instance = h_rgb;
    int frames = 0;
    for (int p = 0; p < world->graph.position_count(); p += every) {
      for (int rotation = 0; rotation < 360; rotation += world->protocol.rotate_step_deg) {
        for (int horizon = world->protocol.horizon_min_deg;
             horizon <= world->protocol.horizon_max_deg; horizon += world->protocol.look_step_deg) {
          AgentPose pose;
          pose.ix = world->graph.position(p).ix;
          pose.iz = world->graph.position(p).iz;
          pose.floor_y = world->graph.position(p).floor_y;
          pose.rotation = rotation;
          pose.horizon = horizon;
          const Frame all = r.render(pose, world->protocol, kSensorAll);
          if (options().cull_back_faces) {
            const Frame& other = both_sides.render(pose, world->protocol, kSensorAll);
            long differ = 0;
            for (std::size_t i = 0; i < all.instance.size(); ++i)
              differ += all.instance[i] != other.instance[i] || all.depth[i] != other.depth[i] ||
                        std::memcmp(&all.rgb[3 * i], &other.rgb[3 * i], 3) != 0;
            culled_differ_frames += differ > 0;
            culled_differ_pixels += differ;
          }
          mismatches += r.render(pose, world->protocol, kSensorRgb).rgb != all.rgb;
          mismatches += r.render(pose, world->protocol, kSensorDepth).depth != all.depth;
          mismatches += r.render(pose, world->protocol, kSensorInstance).instance != all.instance;
          h_rgb = fnv1a(h_rgb, all.rgb.data(), all.rgb.size());
          h_depth = fnv1a(h_depth, all.depth.data(), all.depth.size() * sizeof(float));
          h_instance = fnv1a(h_instance, all.instance.data(), all.instance.size() * 4);
          ++frames;
        }
      }
    }
    std::printf("%d px, %d frames: rgb %016llx depth %016llx instance %016llx\n", size, frames,
                (unsigned long long)h_rgb, (unsigned long long)h_depth,
                (unsigned long long)h_instance);
  }
  if (mismatches)
    std::printf("%d buffers differ between RGB/depth/instance-only and all sensors\n", mismatches);
  if (options().cull_back_faces)
    std::printf("with both sides drawn: %ld frames, %ld pixels differ\n", culled_differ_frames,
                culled_differ_pixels);
  return mismatches ? 1 : 0;
}

long minor_faults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_minflt;
}

// Minor page faults per 500 frames since `faults_before`.
void report_faults(benchmark::State& state, long faults_before) {
  state.counters["faults_per_500"] = 500.0 * double(minor_faults() - faults_before) /
                                     double(std::max<int64_t>(state.iterations(), 1));
}

void report(benchmark::State& state, Renderer& r) {
  state.counters["fps"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["triangles"] = double(r.stats().triangles);
  state.counters["scene_triangles"] = double(r.scene_triangles());
  state.counters["draws"] = double(r.stats().draw_calls);
  state.counters["ranges"] = double(r.stats().index_ranges);
  state.counters["face_culled"] = double(r.stats().face_culled_triangles);
}

void render_loop(benchmark::State& state, const Scene& scene, unsigned sensors) {
  Renderer& r = renderer_for(scene, int(state.range(0)), state.thread_index());
  const CameraFrame camera = bench_camera();
  r.render(camera, 90.0f, sensors);
  const long faults = minor_faults();
  for (auto _ : state) benchmark::DoNotOptimize(r.render(camera, 90.0f, sensors).width);
  report_faults(state, faults);
  report(state, r);
}

void BM_RenderAllSensors(benchmark::State& state) { render_loop(state, bench_room(), kSensorAll); }
void BM_RenderRgb(benchmark::State& state) { render_loop(state, bench_room(), kSensorRgb); }
void BM_RenderDefaultRoom(benchmark::State& state) {
  if (user_world()) {
    state.SkipWithError("not with --scene");
    return;
  }
  render_loop(state, simple_room(), kSensorAll);
}

// The references: the triangles of the culled frame in one draw, constant
// colour (textured = 0), or in one draw per texture with its texels
// (textured = 1), RGB read back.
void BM_BareLoop(benchmark::State& state) {
  Renderer& r = renderer_for(bench_room(), int(state.range(0)), state.thread_index());
  const CameraFrame camera = bench_camera();
  const Renderer::BareLoop loop =
      state.range(1) ? Renderer::BareLoop::kTextured : Renderer::BareLoop::kUntextured;
  r.render(camera, 90.0f, kSensorRgb);
  r.render_bare(camera, 90.0f, loop);
  const long faults = minor_faults();
  for (auto _ : state) r.render_bare(camera, 90.0f, loop);
  report_faults(state, faults);
  report(state, r);
}

// Renderer and both bare loops alternating frame by frame, so that load from
// other processes hits all alike: medians of each and their ratios (1 = as
// fast as that bare loop): bare_over_ours against the untextured bare loop,
// bare_tex_over_ours against the textured one (the same as bare_over_ours on
// a scene without textures, where both loops draw alike).
void BM_VersusBare(benchmark::State& state) {
  Renderer& r = renderer_for(bench_room(), int(state.range(0)), state.thread_index());
  const CameraFrame camera = bench_camera();
  const unsigned sensors = state.range(1) ? kSensorAll : kSensorRgb;
  std::vector<double> ours, bare, bare_tex;
  using Clock = std::chrono::steady_clock;
  int bare_tex_draws = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    r.render(camera, 90.0f, sensors);
    const auto t1 = Clock::now();
    r.render_bare(camera, 90.0f, Renderer::BareLoop::kUntextured);
    const auto t2 = Clock::now();
    r.render_bare(camera, 90.0f, Renderer::BareLoop::kTextured);
    const auto t3 = Clock::now();
    bare_tex_draws = r.stats().draw_calls;
    ours.push_back(std::chrono::duration<double>(t1 - t0).count());
    bare.push_back(std::chrono::duration<double>(t2 - t1).count());
    bare_tex.push_back(std::chrono::duration<double>(t3 - t2).count());
  }
  auto median = [](std::vector<double>& v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const double m_ours = median(ours), m_bare = median(bare), m_bare_tex = median(bare_tex);
  r.render(camera, 90.0f, sensors);
  state.counters["fps"] = 1.0 / m_ours;
  state.counters["bare_fps"] = 1.0 / m_bare;
  state.counters["bare_tex_fps"] = 1.0 / m_bare_tex;
  state.counters["bare_over_ours"] = m_bare / m_ours;
  state.counters["bare_tex_over_ours"] = m_bare_tex / m_ours;
  state.counters["triangles"] = double(r.stats().triangles);
  state.counters["draws"] = double(r.stats().draw_calls);
  state.counters["ranges"] = double(r.stats().index_ranges);
  state.counters["bare_tex_draws"] = double(bare_tex_draws);
}

// CPU time of every thread of the process (the caller's and llvmpipe's
// rasteriser threads; waiting does not count), ms.
double process_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * double(t.tv_sec) + 1e-6 * double(t.tv_nsec);
}

// Where a frame's time goes (RenderConfig::time_stages: the rasteriser is
// finished before the read-back), the renderer and both bare loops alternating
// frame by frame: medians of each stage, ms, and of the CPU time of all the
// process's threads (cpu_ms, bare_cpu_ms, bare_tex_cpu_ms: less disturbed by
// other processes than wall time, since time spent preempted does not count),
// and the ratios of those CPU times (bare_over_ours_cpu, bare_tex_over_ours_cpu).
// submit includes llvmpipe's vertex shading and binning (done in the draw
// calls), raster its rasterisation and fragment shading (in its rasteriser
// threads).
void BM_Stages(benchmark::State& state) {
  Renderer& r = renderer_for(bench_room(), int(state.range(0)), state.thread_index(), true);
  const CameraFrame camera = bench_camera();
  const unsigned sensors = state.range(1) ? kSensorAll : kSensorRgb;
  r.render(camera, 90.0f, sensors);
  struct Series {
    std::vector<double> submit, raster, rgb, instance, depth, total, cpu;
    void add(const RenderStats& s, double total_ms, double cpu_ms) {
      cpu.push_back(cpu_ms);
      submit.push_back(s.submit_ms);
      raster.push_back(s.raster_ms);
      rgb.push_back(s.read_rgb_ms);
      instance.push_back(s.read_instance_ms);
      depth.push_back(s.read_depth_ms);
      total.push_back(total_ms);
    }
  } ours, bare, bare_tex;
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  std::size_t triangles = 0;
  for (auto _ : state) {
    const double c0 = process_cpu_ms();
    const auto t0 = Clock::now();
    r.render(camera, 90.0f, sensors);
    const auto t1 = Clock::now();
    const double c1 = process_cpu_ms();
    ours.add(r.stats(), ms(t0, t1), c1 - c0);
    triangles = r.stats().triangles;
    r.render_bare(camera, 90.0f, Renderer::BareLoop::kUntextured);
    const auto t2 = Clock::now();
    const double c2 = process_cpu_ms();
    bare.add(r.stats(), ms(t1, t2), c2 - c1);
    r.render_bare(camera, 90.0f, Renderer::BareLoop::kTextured);
    const auto t3 = Clock::now();
    bare_tex.add(r.stats(), ms(t2, t3), process_cpu_ms() - c2);
  }
  auto median = [](std::vector<double>& v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  state.counters["frame_ms"] = median(ours.total);
  state.counters["submit_ms"] = median(ours.submit);
  state.counters["raster_ms"] = median(ours.raster);
  state.counters["read_rgb_ms"] = median(ours.rgb);
  state.counters["read_instance_ms"] = median(ours.instance);
  state.counters["read_depth_ms"] = median(ours.depth);
  state.counters["read_ms"] = median(ours.rgb) + median(ours.instance) + median(ours.depth);
  state.counters["cpu_ms"] = median(ours.cpu);
  state.counters["bare_frame_ms"] = median(bare.total);
  state.counters["bare_cpu_ms"] = median(bare.cpu);
  state.counters["bare_submit_ms"] = median(bare.submit);
  state.counters["bare_raster_ms"] = median(bare.raster);
  state.counters["bare_read_ms"] = median(bare.rgb);
  state.counters["bare_tex_frame_ms"] = median(bare_tex.total);
  state.counters["bare_tex_cpu_ms"] = median(bare_tex.cpu);
  state.counters["bare_tex_submit_ms"] = median(bare_tex.submit);
  state.counters["bare_tex_raster_ms"] = median(bare_tex.raster);
  state.counters["bare_tex_read_ms"] = median(bare_tex.rgb);
  const double cpu_ms = median(ours.cpu);
  state.counters["bare_over_ours_cpu"] = median(bare.cpu) / cpu_ms;
  state.counters["bare_tex_over_ours_cpu"] = median(bare_tex.cpu) / cpu_ms;
  state.counters["triangles"] = double(triangles);
}

BENCHMARK(BM_RenderAllSensors)->Arg(128)->Arg(224)->Arg(300)->UseRealTime();
BENCHMARK(BM_Stages)
    ->ArgsProduct({{128, 224, 300}, {0, 1}})
    ->ArgNames({"px", "all_sensors"})
    ->UseRealTime();
BENCHMARK(BM_VersusBare)
    ->ArgsProduct({{128, 224, 300}, {0, 1}})
    ->ArgNames({"px", "all_sensors"})
    ->UseRealTime();
BENCHMARK(BM_RenderRgb)->Arg(128)->Arg(224)->Arg(300)->UseRealTime();
BENCHMARK(BM_BareLoop)
    ->ArgsProduct({{128, 224, 300}, {0, 1}})
    ->ArgNames({"px", "textured"})
    ->UseRealTime();
BENCHMARK(BM_RenderDefaultRoom)->Arg(224)->UseRealTime();
// Two renderers on two threads. Google Benchmark reports the time per frame of
// both together (wall time / frames of both) and fps summed over them.
BENCHMARK(BM_RenderAllSensors)->Arg(128)->Arg(224)->Arg(300)->Threads(2)->UseRealTime();
BENCHMARK(BM_BareLoop)->Args({224, 0})->Threads(2)->UseRealTime();

}  // namespace
}  // namespace datnav

int main(int argc, char** argv) {
  setenv("LP_NUM_THREADS", "1", 0);  // before any EGL display is initialised
  // Own flags out of argv before Google Benchmark reads it.
  std::vector<char*> rest = {argv[0]};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    std::string* target = a == "--scene"         ? &datnav::options().scene
                          : a == "--up"          ? &datnav::options().up
                          : a == "--pose"        ? &datnav::options().pose
                          : a == "--heap"        ? &datnav::options().heap
                          : a == "--hash-frames" ? &datnav::options().hash_every
                                                 : nullptr;
    if (a == "--no-textures") {
      datnav::options().no_textures = true;
      continue;
    }
    if (a == "--cull-back-faces") {
      datnav::options().cull_back_faces = true;
      continue;
    }
    if (!target) {
      rest.push_back(argv[i]);
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "bench_render: %s needs a value\n", a.c_str());
      return 1;
    }
    *target = argv[++i];
  }
  const auto& o = datnav::options();
  if (o.heap != "keep" && o.heap != "glibc") {
    std::fprintf(stderr, "bench_render: --heap must be keep or glibc, not %s\n", o.heap.c_str());
    return 1;
  }
  if (o.up != "y" && o.up != "z") {
    std::fprintf(stderr, "bench_render: --up must be y or z, not %s\n", o.up.c_str());
    return 1;
  }
  if (o.heap == "keep") datnav::keep_freed_memory();
  if (!o.hash_every.empty()) {
    const int every = std::atoi(o.hash_every.c_str());
    if (every < 1) {
      std::fprintf(stderr, "bench_render: --hash-frames needs a positive step\n");
      return 1;
    }
    return datnav::hash_frames(every);
  }
  benchmark::AddCustomContext("heap", o.heap);
  benchmark::AddCustomContext("scene", o.scene.empty() ? "built-in bench room" : o.scene);
  benchmark::AddCustomContext("textures", o.no_textures ? "dropped" : "kept");
  benchmark::AddCustomContext("back_face_culling", o.cull_back_faces ? "on" : "off");
  int count = static_cast<int>(rest.size());
  argv = rest.data();
  argc = count;
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
