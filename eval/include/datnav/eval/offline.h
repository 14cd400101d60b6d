// State caches of a whole scene library (`datnav cache`), their discovery and
// episode validation for `datnav eval --cache`, and the export in the original
// offline AI2-THOR layout (`datnav export-offline`). docs/offline.md.
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "datnav/base/expected.h"
#include "datnav/env/state_cache.h"
#include "datnav/eval/episodes.h"

namespace datnav {

// Where a cache build stands, for CacheBuildConfig::progress.
struct CacheProgress {
  int scenes_done = 0;           // cached by this build so far
  std::size_t scenes_total = 0;  // to cache (those already complete excluded)
  long states = 0;               // cached so far
  double seconds = 0;            // since the build started
  // Of the work, the share done (0..1): each scene weighs its reachable
  // positions (the mean of the others where scene.json does not say), a scene
  // in progress its share of states written. The ETA comes from it.
  double fraction = 0;
  bool last = false;  // the build has ended: no new counts, end the line
};

// The CLI's bar on stderr: "[===   ] 3/8 scenes  9120 states  410 states/s
// ETA 0m12s" (the bar and the ETA from CacheProgress::fraction), redrawn in
// place; a newline on the last call.
void draw_cache_progress(const CacheProgress& progress);

struct CacheBuildConfig {
  std::string scenes_dir;              // scene library (folders with a scene.json)
  std::string out_dir;                 // cache: one folder per scene
  std::vector<std::string> scene_ids;  // only these (empty: every scene)
  // Of the selected scenes (sorted by id), only every shard_count-th from
  // shard_index: shards i/N for i in 0..N-1 cache every scene exactly once,
  // into the same out_dir (cluster job arrays).
  int shard_index = 0;
  int shard_count = 1;
  StateCacheConfig cache;
  ProtocolConfig protocol;
  // Scenes cached in parallel, each job with its own renderer. The jobs take
  // the scenes largest first (SceneEntry::reachable_positions; ties and
  // scenes that do not say keep their id order), so that no large room is
  // left to run alone at the end. What each scene's cache holds does not
  // depend on the order or on the number of jobs.
  int jobs = 1;
  // Called on the calling thread about every 250 ms while the jobs run (and
  // with the final counts), then once with CacheProgress::last; never when no
  // scene is left to cache. Empty: nothing is said. draw_cache_progress() is
  // the CLI's bar.
  std::function<void(const CacheProgress&)> progress;
  // Optional image features: called once by each job, on its own thread,
  // before its first scene; that job alone calls the function it returns, so
  // the function need not be thread-safe (each job has its own encoder).
  // Empty: no features.
  std::function<StateFeatureFunction()> make_features;
  std::string features_spec;
};

struct CacheBuildSummary {
  int scenes = 0;   // selected
  int built = 0;    // cached now
  int skipped = 0;  // already complete with the same settings (restart)
  long states = 0;  // of the scenes built now
  double seconds = 0;
  bool interrupted = false;
};

// Caches every selected scene; a scene already complete in `out_dir` with the
// same sizes and format is skipped, a half-written one (.partial) is redone.
// `stop` (may be null) is polled between scenes.
Expected<CacheBuildSummary> build_cache(const CacheBuildConfig& config,
                                        const std::atomic<bool>* stop = nullptr);

struct CacheEntry {
  std::string scene_id;
  std::string dir;  // CACHE_DIR/scene_id
  std::string room_type;
  std::string split;
  int floorplan = 0;
  int states = 0;
  int render_size = 0;
  int image_size = 0;
};

// Every complete scene cache under `cache_dir` (reads cache.json files only),
// sorted by scene_id. Fails when the folder is missing, holds no cache, or a
// cache.json is malformed or of another format.
Expected<std::vector<CacheEntry>> discover_cache(const std::string& cache_dir);

// Every episode's scene is in the cache and its start is a cached state; the
// cache's protocol equals `protocol`. Fills Episode::start.floor_y.
Expected<bool> validate_against_cache(std::vector<Episode>& episodes,
                                      const std::vector<CacheEntry>& cache,
                                      const ProtocolConfig& protocol, const std::string& file);

// Where an export stands, for ExportConfig::progress.
struct ExportProgress {
  std::size_t scenes_done = 0, scenes_total = 0;
  double bytes = 0;    // written so far
  double seconds = 0;  // since the export started
  bool last = false;   // the export is written: no new counts, end the line
};

// The CLI's bar on stderr: "[===   ] 3/8 scenes  12.5 MB  ETA 0m04s"; a
// newline on the last call.
void draw_export_progress(const ExportProgress& progress);

struct ExportConfig {
  std::string cache_dir;
  std::string out_dir;
  std::vector<std::string> episode_files;  // val / test episodes -> test_val_split/
  // Called after each scene, then once with ExportProgress::last after the
  // last one; empty: nothing is said. draw_export_progress() is the CLI's bar.
  std::function<void(const ExportProgress&)> progress;
  // Whose rows detr_features_22cls.hdf5 holds (DetectorSpec text): "oracle"
  // (the cache's rule rows, zero features) or the learned detector the cache
  // was built with (its rows, its appearance embedding in the feature columns).
  std::string detector = "oracle";
};

struct ExportSummary {
  int scenes = 0;
  long states = 0;
  int episodes = 0;
  std::uintmax_t bytes = 0;
  std::vector<std::string> split_files;  // test_val_split/*.json and *_22.pkl written
  // What will stop or skew the authors' codes on this export (fewer than the
  // 250 episodes per room type the DAT code runs, a cache rendered at another
  // size than the 300 px its DETR box normalisation assumes); the CLI prints them.
  std::vector<std::string> warnings;
};

// Writes OUT/FloorPlanN/ per cached scene (offline_export.h), OUT/scenes.json
// (datnav scene id <-> folder) and OUT/test_val_split/{room_type}_{split}.json
// with the episodes of `episode_files`, and beside each the pickle the DAT code
// opens, OUT/test_val_split/{room_type}_{split}_22.pkl, with the original
// fields (a list of {scene, glove_embedding, goal_object_type, task_data,
// state}; glove_embedding is the target's one-hot [60, 1] float64 vector over
// the 60 AI2-THOR classes, as in the original files).
Expected<ExportSummary> export_offline(const ExportConfig& config);

}  // namespace datnav
