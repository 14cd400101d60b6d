#include "datnav/dat/torch_info.h"

#include "batched_matmul.h"

#include <torch/torch.h>

#include <algorithm>
#include <mutex>

namespace datnav::dat {

std::string torch_build_info() {
  std::string info = "LibTorch " + std::string(TORCH_VERSION);
  if (torch::cuda::is_available()) {
    info += ", CUDA with " + std::to_string(torch::cuda::device_count()) + " device(s)";
  } else {
    info += ", CPU";
  }
  return info;
}

int set_torch_threads(int threads) {
  const int before = torch::get_num_threads();
  torch::set_num_threads(threads);
  return before;
}

std::vector<std::uint8_t> torch_rng_state() {
  auto generator = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(generator.mutex());
  const auto state = generator.get_state().contiguous();
  const auto* bytes = state.data_ptr<std::uint8_t>();
  return std::vector<std::uint8_t>(bytes, bytes + state.numel());
}

void set_torch_rng_state(const std::vector<std::uint8_t>& state) {
  auto tensor = torch::empty({static_cast<std::int64_t>(state.size())}, torch::kUInt8);
  std::copy(state.begin(), state.end(), tensor.data_ptr<std::uint8_t>());
  auto generator = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(generator.mutex());
  generator.set_state(tensor);
}

double torch_smoke_sum() { return torch::ones({2, 3}, torch::kFloat64).sum().item<double>(); }

std::string batched_products_info() { return matmul_path_info(); }

}  // namespace datnav::dat
