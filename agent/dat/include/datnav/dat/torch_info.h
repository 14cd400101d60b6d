// Build information of the LibTorch that datnav_dat links (no torch types here).
#pragma once

#include <string>

namespace datnav::dat {

// "LibTorch 1.13.0, CPU" or "... CUDA N devices"; also checks that a tensor op runs.
std::string torch_build_info();

// Sum of a 2x3 tensor of ones computed by LibTorch (6): a link-time smoke check.
double torch_smoke_sum();

// LibTorch's intra-op thread count (the process-wide setting); returns the
// previous count.
int set_torch_threads(int threads);

}  // namespace datnav::dat
