// The offline state cache of one scene: every reachable grid state rendered
// once, with its transitions, what is visible from it (ray and pixel tests),
// the detector's noise-free rows, the image and/or encoder features, and the
// optimal action towards every target category. docs/offline.md documents the
// files; cached_environment.h serves it as an environment.
//
// A scene's cache is a folder:
//   cache.json   metadata (format, scene, objects, protocol, sizes, counts)
//   graph.json   the state graph: state keys and the successor of each action
//   states.h5    per-state arrays (poses, visibility, detections, optimal actions)
//   images.h5    uint8 [N, H, W, 3] RGB, when images are cached
//   features.h5  float [N, F], when features are cached
//   learned.h5   a learned detector's rows, when one was named (--detector learned:FILE):
//                present uint8 [N, C], confidence float [N, C], box float [N, C, 4]
//                (pixels at render_size), appearance float [N, C, E]
// States are in NavGraph order: position-major, then rotation index
// (rotation / rotate_step), then horizon index ((horizon - min) / look_step).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "datnav/base/categories.h"
#include "datnav/base/expected.h"
#include "datnav/base/protocol.h"
#include "datnav/nav/motion.h"
#include "datnav/render/egl_context.h"

namespace datnav {

struct World;

// Format tag in cache.json; a cache of another format is refused.
inline constexpr const char* kStateCacheFormat = "datnav-state-cache/1";

struct StateCacheConfig {
  // Side of the square render (pixels) that detections and the pixel
  // visibility test are computed at; 0 renders nothing (no detections, no
  // pixel visibility, no images). A cached environment that renders must ask
  // for this size.
  int render_size = 300;
  int image_size = -1;           // side of the stored RGB images: -1 = render_size, 0 = none
  int compression = 4;           // gzip level of images.h5 (0 = none, 1..9)
  int pixel_min_pixels = 1;      // pixel visibility: mask pixels within 1.5 m needed
  EglContextConfig egl;          // rendering device
  bool cull_back_faces = false;  // RenderConfig::cull_back_faces
  // A learned detector's checkpoint (DetectorSpec learned:FILE): its rows and
  // appearance of every state go to learned.h5 (make_pixel_detector). Empty: none.
  std::string learned_detector;
};

// Computes the feature vector of one state's RGB image (width * height * 3
// bytes); every call must return the same length. Set by callers that have an
// image encoder (the CLI with LibTorch); datnav_sim never links one.
using StateFeatureFunction =
    std::function<Expected<std::vector<float>>(const std::uint8_t* rgb, int width, int height)>;

// Scene metadata copied into cache.json (the scene library's view of it).
struct CacheSceneInfo {
  std::string scene_id;  // folder name in the scene library and in the cache
  std::string room_type;
  std::string split;  // "train", "val", "test" or ""
  int floorplan = 0;
};

// Writes the cache of `world` to the folder `dir`: everything goes to
// `dir`.partial first and is renamed to `dir` when complete, so an interrupted
// run never leaves a folder that looks complete. `progress` (may be empty) is
// told (states done, states) as states are processed; `features` (may be
// empty) adds features.h5 with `features_spec` recorded in cache.json.
Expected<bool> write_state_cache(const World& world, const std::string& dir,
                                 const CacheSceneInfo& info, const StateCacheConfig& config,
                                 const std::function<void(int, int)>& progress = {},
                                 const StateFeatureFunction& features = {},
                                 const std::string& features_spec = "");

struct CachedObject {
  std::string id;                   // datnav object id, e.g. "Toaster_0"
  std::string category;             // scene category
  int target = -1;                  // row in the cache's target set, or -1
  Eigen::Vector3f centre{0, 0, 0};  // world bounding-box centre, m
};

// A scene's cache read back: metadata and every per-state table (images and
// features stay on disk; see StateImageReader). Arrays are indexed by state
// (N = poses.size()), "[N, C]" tables by state * C + row, C the size of the
// cache's target set (the scene's: 22 for ai2thor, 13 for robothor).
struct StateCache {
  std::string dir;
  CacheSceneInfo info;
  std::string scene_name;
  std::string datnav_version;
  ProtocolConfig protocol;
  int render_size = 0;   // 0: nothing was rendered (no detections, no pixel visibility)
  int image_size = 0;    // 0: no images
  int feature_size = 0;  // 0: no features
  std::string features_spec;
  // Name of the target set the rows follow (cache.json "target_set"; caches
  // written before target sets have none and are "ai2thor").
  std::string target_set = "ai2thor";
  std::vector<CachedObject> objects;

  std::vector<AgentPose> poses;           // [N] (floor_y filled)
  std::vector<std::int32_t> transitions;  // [N, 6] successor state of each action
  // Visible objects per state, CSR: objects[offsets[s] .. offsets[s + 1]).
  std::vector<std::int32_t> ray_offsets, ray_objects;      // geometric (ray) test
  std::vector<std::int32_t> pixel_offsets, pixel_objects;  // pixel test (empty when not rendered)
  std::vector<std::uint32_t> ray_targets;  // [N] bit c: a row-c target is ray-visible
  // Noise-free detector rows at render_size (min_pixels 1, default area_scale).
  std::vector<std::int16_t> det_object;  // [N, C] object index, -1 when absent
  std::vector<std::int32_t> det_pixels;  // [N, C] mask pixels, 0 when absent
  std::vector<std::int16_t> det_box;     // [N, C, 4] x0, y0, x1, y1 (pixels, max exclusive)
  std::vector<float> det_confidence;     // [N, C] clean confidence (DetectorConfig defaults)
  // Towards each target category: the first action of a shortest path to a
  // state where it is ray-visible (Done there; the runner's oracle rule: ties
  // broken by kAllActions order), -1 when it cannot be reached or is absent;
  // and the number of actions, Done excluded (-1 likewise).
  std::vector<std::int8_t> optimal_action;  // [N, C]
  std::vector<std::int16_t> distance;       // [N, C]

  int state_count() const { return static_cast<int>(poses.size()); }
  // The target set named by target_set (checked by the reader).
  const TargetSet& targets() const;
  int target_count() const { return targets().size(); }  // C
  int next(int state, Action action) const {
    return transitions[std::size_t(state) * kNumActions + static_cast<int>(action)];
  }
  // State index of a pose, or -1 when it is not a cached state.
  int state_index(const AgentPose& pose) const;

  // The learned detector whose rows learned.h5 holds (its DetectorSpec text,
  // "" when none) and its appearance size E.
  std::string learned_detector;
  int learned_appearance = 0;
  struct LearnedRows {
    std::vector<std::uint8_t> present;  // [N, C]
    std::vector<float> confidence;      // [N, C]
    std::vector<float> box;             // [N, C, 4] pixels at render_size
    std::vector<float> appearance;      // [N, C, E]
  };
  // learned.h5 once load_learned_rows() has read it (shared by copies), else null.
  std::shared_ptr<const LearnedRows> learned;

  // features.h5 rows [N, feature_size] once load_feature_rows() has read them
  // (shared by the copies that cached environments keep), else null.
  std::shared_ptr<const std::vector<float>> feature_rows;

  // Lookup table of state_index() (built by read_state_cache()).
  int min_ix = 0, min_iz = 0, span_x = 0, span_z = 0;
  std::vector<std::int32_t> position_lookup;  // cell -> first state of the position, or -1
};

// cache.json on its own: the metadata of a cache (everything in StateCache
// that does not come from the HDF5 files) and the number of states it
// declares. Every field is checked (present, of its type, numbers in range,
// the protocol consistent); an Error names `file` and the field.
struct StateCacheMeta {
  StateCache cache;  // metadata only: no poses or tables yet
  int states = 0;    // states declared, >= 1
};
Expected<StateCacheMeta> parse_state_cache_meta(std::string_view text, const std::string& file);

// Reads and checks a scene's cache folder: a missing folder or file, another
// format, inconsistent shapes or out-of-range indices fail with a message
// naming the file and the problem.
Expected<StateCache> read_state_cache(const std::string& dir);
// Reads learned.h5 into cache.learned (once); fails when the cache has none.
Expected<bool> load_learned_rows(StateCache& cache);

// Reads cached images (and features) one state at a time. Move-only.
class StateImageReader {
 public:
  // Fails when the cache has no images.h5 or it does not match cache.json.
  static Expected<StateImageReader> open(const StateCache& cache);
  StateImageReader(StateImageReader&&) noexcept;
  StateImageReader& operator=(StateImageReader&&) noexcept;
  ~StateImageReader();
  int size() const;  // image side, pixels
  // RGB of `state` (size * size * 3 bytes, rows top to bottom) into `rgb`.
  Expected<bool> read(int state, std::vector<std::uint8_t>& rgb) const;

 private:
  struct Impl;
  explicit StateImageReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Features of every state, [N, feature_size] row-major (features.h5).
Expected<std::vector<float>> read_state_features(const StateCache& cache);
// Reads them into cache.feature_rows (once; a second call does nothing).
Expected<bool> load_feature_rows(StateCache& cache);

}  // namespace datnav
