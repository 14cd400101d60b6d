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
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "datnav/assets/scene.h"
#include "datnav/base/categories.h"
#include "datnav/base/expected.h"
#include "datnav/render/renderer.h"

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

// What a detector should find in a frame: every instance of the scene's target
// set with mask pixels in it (the labels of train-detector, the truth of
// eval-detector).
struct TruthBox {
  int category = 0;                      // row in the target set
  std::array<float, 4> box{0, 0, 0, 0};  // x0, y0, x1, y1 pixels, max exclusive
  int pixels = 0;                        // mask pixels
};
using FrameTruth = std::vector<TruthBox>;
// `frame` needs the instance buffer.
FrameTruth frame_truth(const Frame& frame, const Scene& scene);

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

// --- Which detector a run uses (`--detector`, Python `detector=`) ---------------
//
//   "oracle"                       the rule above without noise (exact boxes from the mask)
//   "noisy[:miss=M,jitter=J,conf=C,fp=F]"
//                                  the rule above with noise: miss_rate M, box_jitter J,
//                                  confidence_noise C, false_positive_rate F (each 0..1;
//                                  omitted keys take the noisy defaults below)
//   "learned:FILE"                 a detection network trained by `datnav train-detector`
//                                  (LibTorch builds; FILE a detector checkpoint)
//   "learned"                      the shipped one, models/detector-cpu.pt
//   "learned:builtin:NAME"         the shipped models/NAME.pt
struct DetectorSpec {
  enum class Kind { Oracle, Noisy, Learned };
  Kind kind = Kind::Oracle;
  DetectorConfig noise;  // Noisy: the noise fields; Oracle: all zero
  std::string file;      // Learned: the checkpoint
  // The canonical text ("oracle", "noisy:miss=0.2,jitter=0.1,conf=0.1,fp=0.02",
  // "learned:FILE"; for a file with the bytes of a shipped detector, wherever
  // it lies, "learned" (models/detector-cpu.pt) or "learned:builtin:NAME"):
  // what checkpoints and run identities record.
  std::string text() const;
};
// The shipped detectors, found by find_model_file() (file_io.h): the rooms'
// (ai2thor target set; "--detector learned") and the apartments' (robothor;
// "--detector learned:builtin:detector-robothor-cpu").
inline constexpr const char* kShippedDetector = "detector-cpu";
inline constexpr const char* kShippedRobothorDetector = "detector-robothor-cpu";
Expected<std::string> shipped_detector_file(const std::string& name = kShippedDetector);
// The name of the shipped detector whose bytes `file` holds; "" for none.
std::string shipped_detector_name(const std::string& file);
// The noisy detector's defaults (a plain "noisy").
inline constexpr float kNoisyMiss = 0.2f, kNoisyJitter = 0.1f, kNoisyConfidence = 0.1f,
                       kNoisyFalsePositive = 0.02f;

// Parses a spec; fails with one line naming the bad part and what is accepted.
Expected<DetectorSpec> parse_detector_spec(const std::string& text);

// Whether a run with `run` gives what a model trained with the spec text
// `trained` expects: the same kind, the same noise, and for learned detectors
// files with the same bytes (when the trained file cannot be read: the same
// file name). Fails, naming `who` and both detectors, when they differ.
Expected<bool> check_same_detector(const std::string& who, const std::string& trained,
                                   const DetectorSpec& run);

// A detector that reads the RGB pixels (the learned one lives in the LibTorch
// module, agent/dat, and is reached through the factory below so that this
// library never links LibTorch). One per environment; not thread-safe.
class PixelDetector {
 public:
  virtual ~PixelDetector() = default;
  // One row per category of the target set the detector was made for, and
  // rows() * appearance_dim() appearance values (row-major; zeros for an absent
  // row). `rgb` is width * height * 3 bytes.
  virtual void detect(const std::uint8_t* rgb, int width, int height, Detections& rows,
                      std::vector<float>& appearance) = 0;
  virtual int appearance_dim() const = 0;
  virtual std::string spec() const = 0;  // "learned:FILE"
};

// Makes the pixel detector of FILE for `targets` (refusing a file trained on
// another target set). Registered by the LibTorch build (tools/main.cpp, the
// Python module); without one, make_pixel_detector fails saying so.
using PixelDetectorFactory = std::function<Expected<std::unique_ptr<PixelDetector>>(
    const std::string& file, const TargetSet& targets)>;
void register_pixel_detector_factory(PixelDetectorFactory factory);
Expected<std::unique_ptr<PixelDetector>> make_pixel_detector(const std::string& file,
                                                             const TargetSet& targets);

}  // namespace datnav
