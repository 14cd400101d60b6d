// Training of datnav's own image encoder ("cnn:FILE", image_encoder.h) on
// renders of the simulator, with a pretext task (docs/image-encoder.md):
//   1. which of the 22 target categories are in view: a category is "in view"
//      when its instance-mask pixels cover at least min_category_fraction of
//      the image (multi-label, binary cross-entropy on a linear head over the
//      channels x grid x grid features);
//   2. coarse depth: the mean depth (m, along the view axis, capped at
//      max_depth_m; pixels showing nothing count as max_depth_m) of each of the
//      grid x grid cells (L1 loss on a 1x1-convolution head).
// loss = BCE + depth_weight * L1. The heads are discarded; only the backbone
// is saved. Torch-free façade.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "datnav/base/expected.h"

namespace datnav::dat {

struct EncoderTrainingConfig {
  int channels = 32;      // output feature channels (cpu preset: 32)
  int grid = 7;           // output cells per side (both presets: 7)
  int size = 96;          // network input side, pixels (renders are area-resampled to it)
  int width = 16;         // first convolution's channels (then 2x, 4x, 4x)
  int render_size = 300;  // renders are render_size x render_size (the eval default)
  // The defaults are those of the shipped models/encoder-cpu.pt.
  int samples = 6000;      // training renders in all, spread evenly over the training scenes
  int val_samples = 1000;  // validation renders in all, over the validation scenes
  int epochs = 15;
  int batch = 32;
  float learning_rate = 2e-3f;           // Adam
  float min_category_fraction = 0.005f;  // of the image's pixels: a category is in view
  float max_depth_m = 8.0f;
  float depth_weight = 0.25f;  // per metre of L1 depth error
  bool flip = true;            // random horizontal flips of training images (and depth cells)
  int threads = 1;             // torch intra-op threads (1: bit-identical runs)
  std::uint64_t seed = 0;      // which states are rendered, initialisation, batch order
};

struct CategoryFigures {
  std::string category;
  int val_positives = 0;  // validation renders where it is in view
  double ap = 0;          // average precision of the category head on validation
  double chance_ap = 0;   // a random/constant scorer's AP: the positive share
};

struct EncoderTrainingReport {
  int train_samples = 0, val_samples = 0;
  double render_seconds = 0, train_seconds = 0;
  double initial_loss = 0;  // pretext loss on the training renders before training
  double final_loss = 0;    // the same after training
  double val_loss = 0;      // pretext loss on the validation renders after training
  // Category head on validation, over categories with at least one positive.
  double val_map = 0, val_chance_map = 0;
  double val_accuracy = 0;           // per (render, category), threshold 0.5
  double val_majority_accuracy = 0;  // predicting each category's training majority
  // Depth head on validation: mean |error| per cell, m, and that of predicting
  // the training mean of each cell.
  double val_depth_mae_m = 0, val_depth_mean_mae_m = 0;
  std::vector<CategoryFigures> categories;  // the 22 in categories.h order
  std::string summary() const;              // multi-line, human readable
};

using TrainingProgress = std::function<void(const std::string& line)>;

// Renders config.samples states of `train_scenes` and config.val_samples of
// `val_scenes` (scene folders; both non-empty), trains, writes the encoder to
// `out` (cnn:FILE format) and returns the figures. Deterministic in the seed
// (with threads = 1). Fails naming a scene that cannot be opened or rendered,
// or `out` when it cannot be written.
Expected<EncoderTrainingReport> train_image_encoder(const std::vector<std::string>& train_scenes,
                                                    const std::vector<std::string>& val_scenes,
                                                    const EncoderTrainingConfig& config,
                                                    const std::string& out,
                                                    const TrainingProgress& progress = {});

// Writes an untrained (seeded random) encoder of these sizes to `out`.
Expected<bool> write_untrained_encoder(const std::string& out, const EncoderTrainingConfig& config);

}  // namespace datnav::dat
