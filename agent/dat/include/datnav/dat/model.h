// The DAT network family behind a torch-free façade (pimpl): search thinking
// (DOA association + image attention), navigation thinking (TAMSA or another
// aggregator over the egocentric TOMG), adaptive fusion, LSTM, actor and critic.
//
// Inputs are plain float arrays with documented layouts; the model keeps the
// LSTM state of a batch of independent agents between step() calls.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "datnav/base/expected.h"
#include "datnav/dat/config.h"

namespace datnav::dat {

// One agent's input at one step.
struct StepInput {
  std::vector<float> image;    // image_channels x grid x grid (channel-major)
  std::vector<float> objects;  // 22 rows x object_dim(): appearance, box 4 (/ image size),
                               // confidence, target indicator
  int target = 0;              // target category 0..21
  int previous_action = -1;    // 0..5, or -1 at the first step
  std::vector<float> tomg;     // tomg_length x 11 (Tomg::features), zero-filled
  int tomg_valid = 0;          // valid TOMG rows (0: NT is exactly zero)
};

struct StepOutput {
  std::array<float, kNumActions> logits{};
  float value = 0;
  std::vector<float> navigation;  // NT (nav_hidden values; empty when the variant has none)
};

// Sizes of the intermediate features, for tests and documentation.
struct ModelDims {
  int search = 0;      // ST
  int navigation = 0;  // NT (0 without navigation thinking)
  int fusion = 0;      // LSTM input
  int lstm = 0;
  std::int64_t parameters = 0;
};

class DatModel {
 public:
  // A fresh model with weights drawn from `seed`; an invalid config is refused.
  static Expected<DatModel> create(const DatConfig& config, std::uint64_t seed);
  // Loads a checkpoint written by save(); a corrupt file or a file whose
  // parameters do not match its config is refused with a message naming what.
  static Expected<DatModel> load(const std::string& path);
  Expected<bool> save(const std::string& path) const;

  DatModel(DatModel&&) noexcept;
  DatModel& operator=(DatModel&&) noexcept;
  ~DatModel();

  const DatConfig& config() const;
  ModelDims dims() const;
  std::vector<std::string> parameter_names() const;

  // Dropout on (training) or off (evaluation; the default).
  void set_training(bool training);
  // Zeroes the LSTM state of `batch` agents.
  void reset(int batch);
  // Zeroes the LSTM state of agent `index` only (a new episode in a batch).
  void reset_agent(int index);
  // One step for every agent of the batch (inputs.size() must equal the batch
  // of the last reset); advances the LSTM state. No gradients are kept.
  std::vector<StepOutput> step(const std::vector<StepInput>& inputs);

  // Diagnostics: runs `steps` (each a batch) from a zero state with gradients,
  // backpropagates the sum of logits and values, and returns the parameters
  // whose gradient is missing or all zero.
  std::vector<std::string> parameters_without_gradient(
      const std::vector<std::vector<StepInput>>& steps);

  struct Impl;  // defined in model.cpp (LibTorch)
  Impl& impl() { return *impl_; }

 private:
  explicit DatModel(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace datnav::dat
