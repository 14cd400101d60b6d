// A detector model standing in for DETR in the paper: from the instance mask,
// per target category (categories.h order) the best box and a confidence.
//
// Model (docs/rendering.md): for each category of the scene's target set
// (Scene::targets(), categories.h: 22 rows for ai2thor, 13 for robothor), the instance with
// most mask pixels gives the box (its pixel bounding box, xyxy, exclusive max)
// and the clean confidence c = 1 - exp(-a / area_scale), a = its pixel share
// of the image. Noise, when enabled, jitters boxes and confidences, drops true
// detections and adds false positives, all from a counter-based RNG keyed by
// (seed, frame_key, category), so results never depend on threads or order.
// With the defaults (noise off) it is an oracle detector.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "datnav/sim/categories.h"
#include "datnav/sim/renderer.h"
#include "datnav/sim/scene.h"

namespace datnav {

struct DetectorConfig {
  float area_scale = 0.002f;  // pixel share at which the clean confidence reaches 1 - 1/e
  int min_pixels = 1;         // fewer mask pixels: not detected
  // Noise (all 0: oracle detector).
  float box_jitter = 0.0f;           // std. dev. of each box edge, as a fraction of box size
  float confidence_noise = 0.0f;     // std. dev. added to the confidence (then clamped 0..1)
  float miss_rate = 0.0f;            // probability of dropping a true detection
  float false_positive_rate = 0.0f;  // probability per absent category and frame
  float false_positive_max_confidence = 0.6f;  // false positives: confidence uniform in (0, max)
  std::uint64_t seed = 0;
};

struct Detection {
  bool present = false;  // false: confidence 0 and an all-zero box
  float confidence = 0;
  std::array<float, 4> box{0, 0, 0, 0};  // x0, y0, x1, y1 in pixels, x1/y1 exclusive
  int object = -1;                       // Scene::objects index; -1 for a false positive
  int pixels = 0;                        // mask pixels of that object
};

// One row per category of the target set, in the set's order.
using Detections = std::vector<Detection>;

// The two stages of Detector::detect(), exposed so that a state cache can store
// the noise-free rows once and re-apply the seeded noise at run time
// (cached_environment.h) with exactly the live arithmetic.
// Clean confidence of an instance covering `pixels` of a width x height image.
float clean_detection_confidence(int pixels, int width, int height, const DetectorConfig& config);
// The noise of `config` applied to noise-free rows (any number) of a width x height frame,
// keyed by `frame_key` (the same key Detector::detect() takes).
Detections apply_detection_noise(Detections clean, int width, int height, std::uint64_t frame_key,
                                 const DetectorConfig& config);

class Detector {
 public:
  // Rows are the categories of scene.targets().
  Detector(const Scene& scene, const DetectorConfig& config = {});
  // `frame` needs the instance buffer; `frame_key` identifies the frame for the
  // RNG (e.g. episode * 4096 + step).
  Detections detect(const Frame& frame, std::uint64_t frame_key) const;
  const DetectorConfig& config() const { return config_; }
  int rows() const { return rows_; }  // detect() returns this many rows

 private:
  DetectorConfig config_;
  int rows_ = 0;
  std::vector<int> category_of_;  // object -> target category index, or -1
};

}  // namespace datnav
