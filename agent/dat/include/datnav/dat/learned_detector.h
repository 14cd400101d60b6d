// datnav's learned object detector (`datnav train-detector`, `--detector
// learned:FILE`): a small CenterNet-style network that reads the RGB image and
// gives, per category of a target set, a box, a confidence and an appearance
// embedding (what the paper takes from DETR). Torch-free façade; see
// docs/detector.md for the architecture, the training and the measured figures.
//
// Network (input: the frame area-resampled to size x size, values (v - 0.5) / 0.25):
//   3x3/2 conv (width) -> 3x3/2 (2 width) -> 3x3/2 (4 width) -> 3x3/1 (4 width)
//   -> 3x3/1 dilation 2 (4 width), ReLU after each: a stride-8 map F of
//   (size / 8)^2 cells;
//   embedding E = 1x1 conv of F (embed channels); heatmap H = 1x1 conv of relu(E)
//   (one channel per category, sigmoid); box B = 3x3 conv of F (4 channels: the
//   log of the distances from the cell centre to the left, top, right and
//   bottom edges as fractions of the image side).
// Row of category c: the cell k with the highest H_c; confidence H_c(k), box from
// B(k), appearance relu(E(k)); present when the confidence >= min_confidence.
// Training: CenterNet's focal loss on Gaussian heatmaps at the instance-mask
// boxes' centres, and L1 on the log box distances at cells near each centre.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "datnav/base/expected.h"
#include "datnav/render/detector.h"

namespace datnav::dat {

struct DetectorTrainingConfig {
  std::string target_set = "ai2thor";  // categories.h; rows of the detector
  // The defaults are those of the shipped models/detector-cpu.pt.
  int size = 160;         // network input side, pixels (20 x 20 cells)
  int width = 32;         // channels of the first convolution (then 2x, 4x)
  int embed = 16;         // appearance embedding size (cpu preset: 16)
  int render_size = 300;  // renders are render_size x render_size (eval default)
  int samples = 16000;    // training renders in all, over the training scenes
  int val_samples = 800;  // validation renders in all, over the val scenes
  int epochs = 20;
  int batch = 32;
  float learning_rate = 2e-3f;   // Adam, decayed to 0 over the epochs (cosine)
  float box_weight = 1.0f;       // of the L1 loss of the log box distances
  float min_confidence = 0.05f;  // rows below are absent
  bool flip = true;              // random horizontal flips of training images
  int threads = 1;               // torch intra-op threads (1: bit-identical runs)
  std::uint64_t seed = 0;        // rendered states, initialisation, batch order
  bool resume = false;  // continue from OUT/resume.pt (same configuration) after the last epoch
  // Stop after this many epochs in this process (0: run to the end), leaving
  // OUT/resume.pt for a later --resume: long trainings split over sessions.
  int stop_after = 0;
};

// One epoch of training (OUT/log.csv, `datnav plot curves OUT`).
struct DetectorEpoch {
  int epoch = 0;
  double train_loss = 0, val_loss = 0;
  double seconds = 0;  // since the start of training (of this process)
};

struct DetectorTrainingReport {
  int train_samples = 0, val_samples = 0;
  double render_seconds = 0, train_seconds = 0;
  double initial_loss = 0;  // training loss before the first update (or on resume)
  std::vector<DetectorEpoch> epochs;
  std::string file;  // OUT/detector.pt ("" when stopped early by stop_after)
  bool finished = false;
};

using DetectorProgress = std::function<void(const std::string& line)>;

// Renders config.samples reachable states of `train_scenes` and
// config.val_samples of `val_scenes` (scene folders), labels every visible
// instance of the target set from the instance sensor, trains and writes
// OUT/detector.pt, OUT/log.csv and, after every epoch, OUT/resume.pt (removed at
// the end). Deterministic in the seed with threads = 1, resumed or not.
Expected<DetectorTrainingReport> train_detector(const std::vector<std::string>& train_scenes,
                                                const std::vector<std::string>& val_scenes,
                                                const DetectorTrainingConfig& config,
                                                const std::string& out_dir,
                                                const DetectorProgress& progress = {});

// Writes an untrained (seeded random) detector of these sizes to `file` (tests).
Expected<bool> write_untrained_detector(const std::string& file,
                                        const DetectorTrainingConfig& config);

// The detector of `file` (a detector.pt, or a folder holding one) for a scene of
// `targets`: refuses a missing or corrupt file and one trained on another target
// set, naming the file.
Expected<std::unique_ptr<PixelDetector>> make_learned_detector(const std::string& file,
                                                               const TargetSet& targets);

// What a detector file says about itself (for checks before a run).
struct LearnedDetectorInfo {
  std::string target_set;
  int size = 0, width = 0, embed = 0;
  float min_confidence = 0;
  std::string info;  // how it was trained
};
Expected<LearnedDetectorInfo> read_learned_detector_info(const std::string& file);

}  // namespace datnav::dat
