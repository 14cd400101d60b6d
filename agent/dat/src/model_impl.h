// DatModel's private state (internal to datnav_dat; includes LibTorch).
#pragma once

#include <cassert>
#include <cstring>
#include <string>
#include <tuple>
#include <vector>

#include "datnav/dat/model.h"
#include "modules.h"

namespace datnav::dat {

struct DatModel::Impl {
  DatConfig config;
  DatNet net{nullptr};
  std::tuple<torch::Tensor, torch::Tensor> state;
  int batch = 0;

  explicit Impl(const DatConfig& c) : config(c), net(DatNet(c)) {
    net->eval();
    reset(1);
  }

  void reset(int b) {
    batch = b;
    state = net->zero_state(b);
  }

  // One tensor per field, filled through raw pointers (a per-row tensor
  // index costs more than the copy at training batch sizes).
  StepBatch make_batch(const std::vector<StepInput>& inputs) const {
    std::vector<const StepInput*> rows;
    rows.reserve(inputs.size());
    for (const auto& in : inputs) rows.push_back(&in);
    return make_batch(rows);
  }
  // T steps of B inputs as one batch of T * B rows, step-major.
  StepBatch make_batch(const std::vector<std::vector<StepInput>>& steps) const {
    std::vector<const StepInput*> rows;
    for (const auto& step : steps) {
      for (const auto& in : step) rows.push_back(&in);
    }
    return make_batch(rows);
  }
  StepBatch make_batch(const std::vector<const StepInput*>& inputs) const {
    const auto b = static_cast<std::int64_t>(inputs.size());
    const int grid = config.image_grid, length = config.tomg_length;
    const std::size_t image = static_cast<std::size_t>(config.image_dim()),
                      objects =
                          static_cast<std::size_t>(config.num_categories()) * config.object_dim(),
                      tomg = static_cast<std::size_t>(length) * config.memory_node_inputs();
    StepBatch out;
    out.image = torch::empty({b, config.image_channels, grid, grid});
    out.objects = torch::empty({b, config.num_categories(), config.object_dim()});
    out.target = torch::empty({b}, torch::kInt64);
    out.previous_action = torch::zeros({b, kNumActions});
    out.tomg = torch::empty({b, length, config.memory_node_inputs()});
    float* image_out = out.image.data_ptr<float>();
    float* objects_out = out.objects.data_ptr<float>();
    float* tomg_out = out.tomg.data_ptr<float>();
    float* action_out = out.previous_action.data_ptr<float>();
    std::int64_t* target_out = out.target.data_ptr<std::int64_t>();
    out.tomg_valid.reserve(inputs.size());
    for (std::int64_t i = 0; i < b; ++i) {
      const auto& in = *inputs[static_cast<std::size_t>(i)];
      assert(in.image.size() == image);
      assert(in.objects.size() == objects);
      assert(in.tomg.size() == tomg);
      assert(in.target >= 0 && in.target < config.num_categories());
      assert(in.tomg_valid >= 0 && in.tomg_valid <= length);
      const auto row = static_cast<std::size_t>(i);
      std::memcpy(image_out + row * image, in.image.data(), image * sizeof(float));
      std::memcpy(objects_out + row * objects, in.objects.data(), objects * sizeof(float));
      std::memcpy(tomg_out + row * tomg, in.tomg.data(), tomg * sizeof(float));
      target_out[i] = in.target;
      if (in.previous_action >= 0) action_out[row * kNumActions + in.previous_action] = 1.0f;
      out.tomg_valid.push_back(in.tomg_valid);
    }
    return out;
  }
};

// Checkpoint pieces shared with the trainer (model.cpp).
void write_model(const DatModel::Impl& impl, torch::serialize::OutputArchive& archive);
// Atomic: written to PATH.tmp, then renamed.
// Writes `archive` to PATH.tmp, then renames it to `path` (atomic); `what`
// names the file's kind in the error message.
Expected<bool> save_archive(torch::serialize::OutputArchive& archive, const std::string& path,
                            const std::string& what = "DAT checkpoint");
Expected<bool> open_archive(const std::string& path, torch::serialize::InputArchive& archive);

}  // namespace datnav::dat
