// cache and export-offline: offline state datasets (docs/offline.md).
#include <atomic>
#include <csignal>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "common.h"
#include "datnav/eval/offline.h"
#include "datnav/eval/runner.h"
#ifdef DATNAV_HAVE_TORCH
#include "datnav/dat/image_encoder.h"
#endif

namespace datnav::cli {
namespace {

std::atomic<bool> g_cache_interrupted{false};
extern "C" void on_cache_interrupt(int) { g_cache_interrupted = true; }

std::vector<std::string> split_commas(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

}  // namespace

Runner add_cache(CLI::App& app) {
  auto* command = app.add_subcommand(
      "cache",
      "Cache every reachable grid state of every scene: transitions, visible objects (ray and "
      "pixel tests), detector rows, images and/or encoder features, optimal actions towards "
      "every target (HDF5 + JSON, docs/offline.md). Restartable: complete scenes are skipped, "
      "a scene is renamed into place only when finished");
  auto config = std::make_shared<CacheBuildConfig>();
  auto only = std::make_shared<std::string>();
  auto features = std::make_shared<std::string>();
  auto feature_shape = std::make_shared<std::string>("512,7");
  auto quiet = std::make_shared<bool>(false);
  command->add_option("--scenes", config->scenes_dir, "Folder of scene folders (gen-scenes)")
      ->required();
  command->add_option("--out", config->out_dir, "Cache folder (one sub-folder per scene)")
      ->required();
  command
      ->add_option("--size", config->cache.render_size,
                   "Render side in pixels for detections and pixel visibility (0: no rendering, "
                   "no detections, no images); eval --cache must use the same --size")
      ->check(CLI::Range(0, 4096))
      ->capture_default_str();
  command
      ->add_option("--image-size", config->cache.image_size,
                   "Side of the stored RGB images, pixels (-1: --size, 0: no images)")
      ->check(CLI::Range(-1, 4096))
      ->capture_default_str();
  command->add_option("--compression", config->cache.compression, "gzip level of images.h5 (0-9)")
      ->check(CLI::Range(0, 9))
      ->capture_default_str();
  command
      ->add_option("--features", *features,
                   "Image encoder spec (cell-colour, cnn:FILE, builtin:NAME, torchscript:FILE; "
                   "LibTorch builds) whose features are cached per state in features.h5")
      ->capture_default_str();
  command
      ->add_option("--feature-shape", *feature_shape,
                   "CHANNELS,GRID of the encoder's feature map (--features)")
      ->capture_default_str();
  command->add_option("--only", *only, "Only these scene ids, comma separated");
  auto shard = std::make_shared<std::string>("0/1");
  command
      ->add_option("--shard", *shard,
                   "i/N: cache every N-th scene (sorted by id) starting at i, into the same "
                   "--out (cluster job arrays; `datnav submit cache`)")
      ->capture_default_str();
  command->add_option("--jobs", config->jobs, "Scenes cached in parallel (one renderer each)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  command->add_option("--device", config->cache.egl.device, "EGL device: auto, cpu, N or cuda:N")
      ->capture_default_str();
  add_cull_back_faces_flag(*command, config->cache.cull_back_faces);
  auto detector = std::make_shared<std::string>("oracle");
  command
      ->add_option("--detector", *detector,
                   "learned:FILE also caches that learned detector's rows and appearance per "
                   "state (learned.h5), which eval/train --cache --detector learned:FILE then "
                   "serve; oracle and noisy need nothing extra (the noise-free rows are always "
                   "cached and the noise is applied at run time)")
      ->capture_default_str();
  command->add_flag("--quiet", *quiet, "No progress bar");
  return [config, only, shard, features, feature_shape, quiet, detector]() {
    auto spec = parse_detector_spec(*detector);
    if (!spec) return fail(spec.error().message);
    config->cache.learned_detector =
        spec->kind == DetectorSpec::Kind::Learned ? spec->file : std::string();
    config->scene_ids = split_commas(*only);
    auto parsed = parse_shard(*shard);
    if (!parsed) return fail(parsed.error().message);
    config->shard_index = parsed->first;
    config->shard_count = parsed->second;
    if (!*quiet) config->progress = draw_cache_progress;
    if (!features->empty()) {
#ifdef DATNAV_HAVE_TORCH
      int channels = 0, grid = 0;
      char tail = 0;
      if (std::sscanf(feature_shape->c_str(), "%d,%d%c", &channels, &grid, &tail) != 2)
        return fail("--feature-shape \"" + *feature_shape + "\": expected CHANNELS,GRID");
      // The spec is checked here, before any job starts; then each job makes
      // its own encoder and encodes its frames with no lock between the jobs.
      auto encoder = dat::make_image_encoder(*features, channels, grid);
      if (!encoder) return fail(encoder.error().message);
      const std::string spec = *features;
      config->make_features = [spec, channels, grid]() {
        auto made = dat::make_image_encoder(spec, channels, grid);
        if (!made) {
          const Error error = made.error();
          return StateFeatureFunction(
              [error](const std::uint8_t*, int, int) -> Expected<std::vector<float>> {
                return error;
              });
        }
        std::shared_ptr<dat::ImageEncoder> mine(std::move(made).value());
        return StateFeatureFunction([mine](const std::uint8_t* rgb, int w, int h) {
          return Expected<std::vector<float>>(mine->encode(rgb, w, h));
        });
      };
      config->features_spec = *features;
#else
      return fail("--features needs a LibTorch build (DATNAV_WITH_TORCH=ON)");
#endif
    }
    std::signal(SIGINT, on_cache_interrupt);
    std::signal(SIGTERM, on_cache_interrupt);
    auto summary = build_cache(*config, &g_cache_interrupted);
    if (!summary) return fail(summary.error().message);
    std::cerr << "cached " << summary->built << " scenes (" << summary->skipped
              << " already complete), " << summary->states << " states in " << summary->seconds
              << " s -> " << config->out_dir << "\n";
    if (summary->interrupted) {
      std::cerr << "datnav: interrupted; finished scenes are kept, rerun the same command\n";
      return 130;
    }
    return 0;
  };
}

Runner add_export_offline(CLI::App& app) {
  auto* command = app.add_subcommand(
      "export-offline",
      "Write a state cache in the original offline AI2-THOR layout read by the DAT, DOA, HOZ, "
      "SAVN and VTNet codes: per scene graph.json, grid.json, visible_object_map_1.5.json, "
      "optimal_action.json, images.hdf5, detr_features_22cls.hdf5, plus test_val_split/ "
      "episode lists (docs/offline.md; tools/offline/ computes ResNet18 / DETR features)");
  auto config = std::make_shared<ExportConfig>();
  auto quiet = std::make_shared<bool>(false);
  command->add_option("--cache", config->cache_dir, "Cache folder (datnav cache)")->required();
  command->add_option("--out", config->out_dir, "Output folder (one FloorPlanN folder per scene)")
      ->required();
  command
      ->add_option("--episodes", config->episode_files,
                   "Episode files (gen-episodes, val and/or test) for test_val_split/")
      ->expected(1, -1);
  command->add_flag("--quiet", *quiet, "No progress bar");
  command
      ->add_option("--detector", config->detector,
                   "Whose rows detr_features_22cls.hdf5 holds: oracle (the cache's rule rows, "
                   "zero features) or the learned detector the cache was built with (learned, "
                   "learned:FILE: its rows, its appearance embedding in the first feature "
                   "columns, where DETR's features go)")
      ->capture_default_str();
  return [config, quiet]() {
    if (!*quiet) config->progress = draw_export_progress;
    auto summary = export_offline(*config);
    if (!summary) return fail(summary.error().message);
    std::cout << "exported " << summary->scenes << " scenes, " << summary->states << " states, "
              << summary->episodes << " episodes, " << summary->bytes / 1e6 << " MB -> "
              << config->out_dir << "\n";
    std::cout << "the DAT code runs 250 episodes per room type from each test_val_split/*_22.pkl\n";
    for (const auto& w : summary->warnings) std::cerr << "datnav: warning: " << w << "\n";
    return 0;
  };
}

}  // namespace datnav::cli
