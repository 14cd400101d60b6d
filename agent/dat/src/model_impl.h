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

  StepBatch make_batch(const std::vector<StepInput>& inputs) const {
    const auto b = static_cast<std::int64_t>(inputs.size());
    const int grid = config.image_grid, length = config.tomg_length;
    StepBatch out;
    out.image = torch::empty({b, config.image_channels, grid, grid});
    out.objects = torch::empty({b, kNumCategories, config.object_dim()});
    out.target = torch::empty({b}, torch::kInt64);
    out.previous_action = torch::zeros({b, kNumActions});
    out.tomg = torch::empty({b, length, kEgoValues});
    for (std::int64_t i = 0; i < b; ++i) {
      const auto& in = inputs[static_cast<std::size_t>(i)];
      assert(static_cast<int>(in.image.size()) == config.image_dim());
      assert(static_cast<int>(in.objects.size()) == kNumCategories * config.object_dim());
      assert(static_cast<int>(in.tomg.size()) == length * kEgoValues);
      assert(in.target >= 0 && in.target < kNumCategories);
      assert(in.tomg_valid >= 0 && in.tomg_valid <= length);
      std::memcpy(out.image[i].data_ptr<float>(), in.image.data(), in.image.size() * sizeof(float));
      std::memcpy(out.objects[i].data_ptr<float>(), in.objects.data(),
                  in.objects.size() * sizeof(float));
      std::memcpy(out.tomg[i].data_ptr<float>(), in.tomg.data(), in.tomg.size() * sizeof(float));
      out.target[i] = in.target;
      if (in.previous_action >= 0) out.previous_action[i][in.previous_action] = 1.0;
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
