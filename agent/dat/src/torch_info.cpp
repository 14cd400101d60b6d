#include "datnav/dat/torch_info.h"

#include <torch/torch.h>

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

double torch_smoke_sum() { return torch::ones({2, 3}, torch::kFloat64).sum().item<double>(); }

}  // namespace datnav::dat
