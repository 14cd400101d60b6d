#include "datnav/eval/offline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>
#include <set>
#include <thread>

#include "datnav/base/categories.h"
#include "datnav/base/file_io.h"
#include "datnav/base/worker_pool.h"
#include "datnav/env/offline_export.h"
#include "datnav/nav/world.h"
#include "datnav/render/detector.h"
#include "datnav/render/egl_context.h"
#include "pickle_writer.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

// Index of each of the 22 targets (categories.h order) in the 60 AI2-THOR
// classes whose one-hot vector the original test_val_split pickles store as
// "glove_embedding" (shape [60, 1], float64).
constexpr int kThorClassIndex[kNumTargetCategories] = {0,  3,  4,  10, 11, 12, 14, 18, 19, 20, 22,
                                                       26, 27, 28, 32, 37, 38, 39, 42, 48, 50, 53};
constexpr int kThorClasses = 60;
// The DAT code evaluates this many episodes of each room type (main_eval.py)
// and normalises DETR boxes by a 300-pixel image (models/DAT.py).
constexpr int kDatEpisodesPerType = 250;
constexpr int kDatImageSize = 300;

// The split list as the original pickle: a list of {scene, glove_embedding,
// goal_object_type, task_data, state}.
std::string split_pickle(const json& list) {
  pickle::Writer w;
  w.begin_list();
  for (const json& e : list) {
    w.begin_dict();
    w.string("scene");
    w.string(e.at("scene").get<std::string>());
    w.string("glove_embedding");
    std::vector<double> one_hot(kThorClasses, 0.0);
    one_hot[kThorClassIndex[*target_category_index(e.at("goal_object_type").get<std::string>())]] =
        1.0;
    w.float64_array(one_hot, kThorClasses, 1);
    w.string("goal_object_type");
    w.string(e.at("goal_object_type").get<std::string>());
    w.string("task_data");
    w.begin_list();
    for (const json& id : e.at("task_data")) w.string(id.get<std::string>());
    w.end_list();
    w.string("state");
    w.string(e.at("state").get<std::string>());
    w.end_dict();
  }
  w.end_list();
  return w.finish();
}

std::string eta_text(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--";
  const int s = static_cast<int>(std::lround(seconds));
  char buffer[32];
  if (s >= 3600)
    std::snprintf(buffer, sizeof buffer, "%dh%02dm", s / 3600, (s / 60) % 60);
  else
    std::snprintf(buffer, sizeof buffer, "%dm%02ds", s / 60, s % 60);
  return buffer;
}

Expected<json> read_json_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return make_error(path, "cannot be read");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    return make_error(path, std::string("malformed JSON: ") + e.what());
  }
}

// A complete cache of `scene_id` with the settings of `config` is already there.
bool already_cached(const fs::path& dir, const StateCacheConfig& config, bool features) {
  const fs::path meta = dir / "cache.json";
  if (!fs::exists(meta)) return false;
  auto j = read_json_file(meta.string());
  if (!j) return false;
  const int image_size = config.image_size < 0 ? config.render_size : config.image_size;
  return j->value("format", "") == kStateCacheFormat &&
         j->value("render_size", -1) == config.render_size &&
         j->value("image_size", -1) == image_size &&
         (j->value("feature_size", 0) > 0) == features &&
         j->value("learned_detector", "") ==
             (config.learned_detector.empty() ? "" : "learned:" + config.learned_detector);
}

bool same_protocol(const ProtocolConfig& a, const ProtocolConfig& b) {
  return a.grid_size == b.grid_size && a.rotate_step_deg == b.rotate_step_deg &&
         a.look_step_deg == b.look_step_deg && a.horizon_min_deg == b.horizon_min_deg &&
         a.horizon_max_deg == b.horizon_max_deg && a.vertical_fov_deg == b.vertical_fov_deg &&
         a.visibility_distance == b.visibility_distance &&
         a.body.camera_height == b.body.camera_height && a.body.radius == b.body.radius;
}

}  // namespace

void draw_cache_progress(const CacheProgress& p) {
  if (p.last) {
    std::fprintf(stderr, "\n");
    return;
  }
  const int done = p.scenes_done;
  const std::size_t todo = p.scenes_total;
  const double elapsed = p.seconds;
  const double f = std::clamp(p.fraction, 0.0, 1.0);
  // The scenes differ in size (largest first), so the time left follows the
  // share of the work done, not the count of scenes.
  const double left = f > 0 ? elapsed * (1 - f) / f : NAN;
  const int width = 30;
  const int filled = static_cast<int>(width * f);
  std::fprintf(stderr, "\r[%s%s] %d/%zu scenes  %ld states  %.0f states/s  ETA %s   ",
               std::string(filled, '=').c_str(), std::string(width - filled, ' ').c_str(), done,
               todo, p.states, elapsed > 0 ? p.states / elapsed : 0.0, eta_text(left).c_str());
  std::fflush(stderr);
}

void draw_export_progress(const ExportProgress& p) {
  if (p.last) {
    std::fprintf(stderr, "\n");
    return;
  }
  const std::size_t done = p.scenes_done, total = p.scenes_total;
  const double elapsed = p.seconds;
  const int width = 30;
  const int filled = static_cast<int>(width * double(done) / total);
  std::fprintf(stderr, "\r[%s%s] %zu/%zu scenes  %.1f MB  ETA %s   ",
               std::string(filled, '=').c_str(), std::string(width - filled, ' ').c_str(), done,
               total, p.bytes / 1e6, eta_text(elapsed / done * (total - done)).c_str());
  std::fflush(stderr);
}

Expected<CacheBuildSummary> build_cache(const CacheBuildConfig& config,
                                        const std::atomic<bool>* stop) {
  if (config.jobs < 1 || config.jobs > 64) return make_error("--jobs", "must be in 1..64");
  auto scenes = discover_scenes(config.scenes_dir);
  if (!scenes) return scenes.error();
  if (config.shard_count < 1 || config.shard_index < 0 || config.shard_index >= config.shard_count)
    return make_error("--shard", "must be i/N with 0 <= i < N");
  std::vector<SceneEntry> selected;
  for (const std::string& id : config.scene_ids) {
    if (std::none_of(scenes->begin(), scenes->end(),
                     [&](const SceneEntry& s) { return s.scene_id == id; }))
      return make_error(config.scenes_dir, "holds no scene \"" + id + "\" (--only)");
  }
  int position = 0;  // among the scenes --only selects
  for (const SceneEntry& s : *scenes) {
    if (config.scene_ids.empty() || std::find(config.scene_ids.begin(), config.scene_ids.end(),
                                              s.scene_id) != config.scene_ids.end()) {
      if (position++ % config.shard_count == config.shard_index) selected.push_back(s);
    }
  }
  std::error_code ec;
  fs::create_directories(config.out_dir, ec);
  if (ec) return make_error(config.out_dir, "cannot be created: " + ec.message());

  CacheBuildSummary summary;
  summary.scenes = static_cast<int>(selected.size());
  std::vector<const SceneEntry*> work;
  for (const SceneEntry& s : selected) {
    if (already_cached(fs::path(config.out_dir) / s.scene_id, config.cache,
                       static_cast<bool>(config.make_features)))
      ++summary.skipped;
    else
      work.push_back(&s);
  }
  // Longest first: the last scene of a run runs on one core while the other
  // jobs sit idle, so it had better be a small one.
  std::stable_sort(work.begin(), work.end(), [](const SceneEntry* a, const SceneEntry* b) {
    return a->reachable_positions > b->reachable_positions;
  });

  // Each scene's weight in CacheProgress::fraction, and how much of it is done
  // (in thousandths of a position, so that the jobs can add it atomically).
  std::vector<double> weight(work.size(), 0.0);
  {
    double known = 0;
    int count = 0;
    for (const SceneEntry* s : work) {
      if (s->reachable_positions > 0) {
        known += s->reachable_positions;
        ++count;
      }
    }
    const double stand_in = count > 0 ? known / count : 1.0;
    for (std::size_t i = 0; i < work.size(); ++i)
      weight[i] = work[i]->reachable_positions > 0 ? work[i]->reachable_positions : stand_in;
  }
  const double total_weight = std::accumulate(weight.begin(), weight.end(), 0.0);
  std::vector<std::atomic<long>> weight_done(work.size());
  for (auto& w : weight_done) w = 0;
  std::atomic<long> states_done{0};
  std::atomic<int> scenes_done{0};
  std::mutex error_mutex;
  std::optional<Error> failure;
  std::atomic<bool> failed{false};
  const auto start = Clock::now();
  WorkQueue queue(work.size());
  auto worker = [&](int) {
    const StateFeatureFunction features =
        config.make_features ? config.make_features() : StateFeatureFunction();
    WorldOptions options;
    options.protocol = config.protocol;
    while (!failed && !(stop && stop->load())) {
      const auto i = queue.next();
      if (!i) return;
      const SceneEntry& s = *work[*i];
      auto fail = [&](const Error& e) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!failure) failure = e;
        failed = true;
      };
      auto world = open_world(s.path, options);
      if (!world) return fail(world.error());
      const CacheSceneInfo info{s.scene_id, s.room_type, s.split, s.floorplan};
      int last = 0;
      auto progress = [&](int done, int total) {
        states_done += done - last;
        last = done;
        if (total > 0) weight_done[*i] = std::lround(1000.0 * weight[*i] * done / total);
      };
      auto written =
          write_state_cache(**world, (fs::path(config.out_dir) / s.scene_id).string(), info,
                            config.cache, progress, features, config.features_spec);
      if (!written) return fail(written.error());
      weight_done[*i] = std::lround(1000.0 * weight[*i]);
      ++scenes_done;
    }
  };
  const int jobs = std::min<int>(config.jobs, std::max<int>(1, static_cast<int>(work.size())));
  if (config.cache.render_size > 0) size_software_rasteriser(jobs);  // before the first renderer
  const std::size_t todo = work.size();
  auto draw = [&] {
    if (!config.progress) return;
    CacheProgress p;
    p.scenes_done = scenes_done.load();
    p.scenes_total = todo;
    p.states = states_done.load();
    p.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    long thousandths = 0;
    for (const auto& w : weight_done) thousandths += w.load();
    p.fraction = total_weight > 0 ? std::min(1.0, thousandths / (1000.0 * total_weight)) : 0.0;
    config.progress(p);
  };
  if (!work.empty()) {
    run_workers(
        jobs, worker,
        [&] {
          if (!failed && !(stop && stop->load())) draw();
        },
        std::chrono::milliseconds(250));
    if (!failed && !(stop && stop->load())) draw();  // the final counts
    if (config.progress) {
      CacheProgress end;
      end.last = true;
      config.progress(end);
    }
  }
  summary.built = scenes_done.load();
  summary.states = states_done.load();
  summary.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  summary.interrupted = stop && stop->load() && summary.built < static_cast<int>(todo);
  if (failure) return *failure;
  return summary;
}

Expected<std::vector<CacheEntry>> discover_cache(const std::string& cache_dir) {
  if (!fs::is_directory(cache_dir)) return make_error(cache_dir, "cache folder not found");
  std::vector<CacheEntry> out;
  int partial = 0;
  for (const auto& entry : fs::directory_iterator(cache_dir)) {
    if (!entry.is_directory()) continue;
    const fs::path meta = entry.path() / "cache.json";
    if (!fs::exists(meta)) {
      partial += entry.path().extension() == ".partial";
      continue;
    }
    auto j = read_json_file(meta.string());
    if (!j) return j.error();
    try {
      const std::string format = j->at("format").get<std::string>();
      if (format != kStateCacheFormat)
        return make_error(meta.string(), "format \"" + format + "\", this datnav reads \"" +
                                             kStateCacheFormat + "\"; rebuild with datnav cache");
      CacheEntry e;
      e.scene_id = entry.path().filename().string();
      e.dir = entry.path().string();
      e.room_type = j->at("room_type").get<std::string>();
      e.split = j->at("split").get<std::string>();
      e.floorplan = j->at("floorplan").get<int>();
      e.states = j->at("states").get<int>();
      e.render_size = j->at("render_size").get<int>();
      e.image_size = j->at("image_size").get<int>();
      out.push_back(std::move(e));
    } catch (const json::exception& e) {
      return make_error(meta.string(), std::string("malformed: ") + e.what());
    }
  }
  if (out.empty())
    return make_error(cache_dir, partial ? "holds only interrupted scene caches (.partial); rerun "
                                           "datnav cache"
                                         : "holds no scene cache (run datnav cache first)");
  std::sort(out.begin(), out.end(),
            [](const CacheEntry& a, const CacheEntry& b) { return a.scene_id < b.scene_id; });
  return out;
}

Expected<bool> validate_against_cache(std::vector<Episode>& episodes,
                                      const std::vector<CacheEntry>& cache,
                                      const ProtocolConfig& protocol, const std::string& file) {
  std::map<std::string, const CacheEntry*> by_id;
  for (const auto& c : cache) by_id[c.scene_id] = &c;
  // One scene's tables in memory at a time.
  std::map<std::string, std::vector<Episode*>> by_scene;
  for (Episode& e : episodes) {
    if (!by_id.count(e.scene_id))
      return make_error(file, "episode " + e.episode_id + ": scene \"" + e.scene_id +
                                  "\" is not in the cache (cache it with datnav cache --only " +
                                  e.scene_id + ")");
    by_scene[e.scene_id].push_back(&e);
  }
  for (const auto& [scene, list] : by_scene) {
    auto c = read_state_cache(by_id.at(scene)->dir);
    if (!c) return c.error();
    if (!same_protocol(c->protocol, protocol))
      return make_error(by_id.at(scene)->dir + "/cache.json",
                        "cached with another protocol (grid, angles, field of view or body) "
                        "than this run");
    for (Episode* e : list) {
      e->start.ix = static_cast<int>(std::lround(e->start_x / protocol.grid_size));
      e->start.iz = static_cast<int>(std::lround(e->start_z / protocol.grid_size));
      const int s = c->state_index(e->start);
      if (s < 0)
        return make_error(file, "episode " + e->episode_id + ": start " +
                                    state_key(e->start, protocol) +
                                    " is not a state of the cache of " + scene);
      e->start.floor_y = c->poses[s].floor_y;
    }
  }
  return true;
}

namespace {

// Per scene id, what the episode lists need of the exported scenes (not their
// whole tables: one scene in memory at a time).
struct ExportIndex {
  std::map<std::string, std::string> folder_of;
  std::map<std::string, std::vector<std::string>> object_ids;  // thor ids (cache order)
  std::map<std::string, std::vector<CachedObject>> objects_of;
  // Whether each object is ray-visible from some state (its
  // visible_object_map_1.5.json list is not empty).
  std::map<std::string, std::vector<bool>> seen_from_some_state;
  std::map<std::string, ProtocolConfig> protocol_of;
};

// The episode files, each checked against the cache.
Expected<std::vector<Episode>> read_export_episodes(const ExportConfig& config,
                                                    const std::vector<CacheEntry>& entries) {
  std::vector<Episode> episodes;
  for (const std::string& f : config.episode_files) {
    auto read = read_episodes(f);
    if (!read) return read.error();
    // Against the protocol the cache was built with (that of its first scene).
    auto first = read_state_cache(entries.front().dir);
    if (!first) return first.error();
    auto valid = validate_against_cache(*read, entries, first->protocol, f);
    if (!valid) return valid.error();
    episodes.insert(episodes.end(), read->begin(), read->end());
  }
  return episodes;
}

// One cached scene into its folder under config.out_dir; its entry of
// scenes.json into `scenes`, what its episodes need into `index`.
Expected<bool> export_one_scene(const CacheEntry& e, const ExportConfig& config,
                                const DetectorSpec& detector, std::set<std::string>& folders,
                                json& scenes, ExportIndex& index, ExportSummary& summary) {
  const bool learned = detector.kind == DetectorSpec::Kind::Learned;
  auto cache = read_state_cache(e.dir);
  if (!cache) return cache.error();
  if (&cache->targets() != &ai2thor_target_set())
    return make_error(e.dir, "its target set is " + cache->target_set +
                                 "; export-offline writes the DAT code's AI2-THOR format, whose "
                                 "targets are the 22 of ai2thor (leave this scene out)");
  std::string folder = thor_scene_name(e.room_type, e.floorplan);
  if (folder.empty() || folders.count(folder)) folder = e.scene_id;
  folders.insert(folder);
  if (learned) {
    if (cache->learned_detector.empty())
      return make_error(e.dir,
                        "holds no learned detector's rows; build the cache with "
                        "datnav cache --detector " +
                            detector.text());
    if (auto same = check_same_detector(e.dir, cache->learned_detector, detector); !same)
      return make_error(e.dir, "holds the rows of " + cache->learned_detector +
                                   ", the export asks for " + detector.text());
    if (auto loaded = load_learned_rows(*cache); !loaded) return loaded.error();
  }
  auto exported =
      export_offline_scene(*cache, (fs::path(config.out_dir) / folder).string(), learned);
  if (!exported) return exported.error();
  summary.bytes += exported->bytes;
  summary.states += exported->states;
  ++summary.scenes;
  index.folder_of[e.scene_id] = folder;
  index.object_ids[e.scene_id] = exported->object_ids;
  scenes.push_back({{"scene_id", e.scene_id},
                    {"folder", folder},
                    {"room_type", e.room_type},
                    {"split", e.split},
                    {"floorplan", e.floorplan},
                    {"states", e.states},
                    {"files", exported->files}});
  if (cache->render_size > 0 && cache->render_size != kDatImageSize)
    summary.warnings.push_back(e.scene_id + " was cached at " + std::to_string(cache->render_size) +
                               " x " + std::to_string(cache->render_size) +
                               " px; the DAT code normalises DETR boxes by " +
                               std::to_string(kDatImageSize) +
                               " px (models/DAT.py), so its box inputs are off: "
                               "cache with --size " +
                               std::to_string(kDatImageSize) + " for it");
  index.objects_of[e.scene_id] = cache->objects;
  std::vector<bool>& seen = index.seen_from_some_state[e.scene_id];
  seen.assign(cache->objects.size(), false);
  for (const std::int32_t o : cache->ray_objects) seen[static_cast<std::size_t>(o)] = true;
  index.protocol_of[e.scene_id] = cache->protocol;
  return true;
}

// test_val_split/{room_type}_{split}.json and the pickles the DAT code opens.
Expected<bool> write_split_files(const ExportConfig& config, const std::vector<CacheEntry>& entries,
                                 const std::vector<Episode>& episodes, const ExportIndex& index,
                                 ExportSummary& summary) {
  std::map<std::string, json> splits;
  std::map<std::string, std::string> split_of;
  for (const auto& e : entries) split_of[e.scene_id] = e.split;
  for (const Episode& e : episodes) {
    const std::vector<CachedObject>& objects = index.objects_of.at(e.scene_id);
    json task = json::array();
    const auto& ids = index.object_ids.at(e.scene_id);
    const std::vector<bool>& seen = index.seen_from_some_state.at(e.scene_id);
    // Only instances visible from some state: the authors' compute_spl takes an
    // instance's empty visibility list as a shortest path of 0, so a never-visible
    // one would give SPL 0 to a successful episode. Their visibility map keeps
    // every object (object_is_visible looks each one up).
    for (std::size_t o = 0; o < objects.size(); ++o) {
      if (objects[o].category == e.object_category && seen[o]) task.push_back(ids[o]);
    }
    const std::string split = split_of[e.scene_id].empty() ? "test" : split_of[e.scene_id];
    splits[e.room_type + "_" + split].push_back(
        {{"scene", index.folder_of.at(e.scene_id)},
         {"goal_object_type", e.object_category},
         {"task_data", task},
         {"state", thor_state_key(e.start, index.protocol_of.at(e.scene_id))},
         {"episode_id", e.episode_id},
         {"optimal_actions", e.optimal_actions}});
    ++summary.episodes;
  }
  if (splits.empty()) return true;
  const fs::path dir = fs::path(config.out_dir) / "test_val_split";
  std::error_code ec;
  fs::create_directories(dir, ec);
  for (const auto& [name, list] : splits) {
    auto written = write_file_atomic((dir / (name + ".json")).string(), list.dump());
    if (!written) return written.error();
    summary.split_files.push_back("test_val_split/" + name + ".json");
    // The pickle the DAT code opens: test_val_split/{type}_{test|val}_22.pkl.
    const std::string pickle_name = name + "_22.pkl";
    auto pickled = write_file_atomic((dir / pickle_name).string(), split_pickle(list));
    if (!pickled) return pickled.error();
    summary.split_files.push_back("test_val_split/" + pickle_name);
    if (static_cast<int>(list.size()) < kDatEpisodesPerType)
      summary.warnings.push_back(
          "test_val_split/" + pickle_name + " holds " + std::to_string(list.size()) +
          " episodes; the DAT code runs " + std::to_string(kDatEpisodesPerType) +
          " per room type (main_eval.py) and fails past the end of the list: generate " +
          std::to_string(kDatEpisodesPerType) + " (gen-episodes --per-type) or lower its count");
  }
  return true;
}

}  // namespace

Expected<ExportSummary> export_offline(const ExportConfig& config) {
  auto detector = parse_detector_spec(config.detector);
  if (!detector) return detector.error();
  if (detector->kind == DetectorSpec::Kind::Noisy)
    return make_error("--detector " + detector->text(),
                      "export-offline writes the oracle's or a cached learned detector's rows");
  auto entries = discover_cache(config.cache_dir);
  if (!entries) return entries.error();
  auto episodes = read_export_episodes(config, *entries);
  if (!episodes) return episodes.error();
  std::error_code ec;
  fs::create_directories(config.out_dir, ec);
  if (ec) return make_error(config.out_dir, "cannot be created: " + ec.message());
  ExportSummary summary;
  ExportIndex index;
  json scenes = json::array();
  std::set<std::string> folders;
  const auto start = Clock::now();
  for (std::size_t i = 0; i < entries->size(); ++i) {
    auto exported =
        export_one_scene((*entries)[i], config, *detector, folders, scenes, index, summary);
    if (!exported) return exported.error();
    if (config.progress) {
      ExportProgress p;
      p.scenes_done = i + 1;
      p.scenes_total = entries->size();
      p.bytes = summary.bytes;
      p.seconds = std::chrono::duration<double>(Clock::now() - start).count();
      config.progress(p);
    }
  }
  if (config.progress) {
    ExportProgress end;
    end.last = true;
    config.progress(end);
  }
  {
    auto written =
        write_file_atomic((fs::path(config.out_dir) / "scenes.json").string(), scenes.dump(1));
    if (!written) return written.error();
  }
  auto splits = write_split_files(config, *entries, *episodes, index, summary);
  if (!splits) return splits.error();
  return summary;
}

}  // namespace datnav
