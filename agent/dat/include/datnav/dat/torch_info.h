// Build information of the LibTorch that datnav_dat links (no torch types here).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace datnav::dat {

// "LibTorch 1.13.0, CPU" or "... CUDA N devices"; also checks that a tensor op runs.
std::string torch_build_info();

// Sum of a 2x3 tensor of ones computed by LibTorch (6): a link-time smoke check.
double torch_smoke_sum();

// LibTorch's intra-op thread count (the process-wide setting); returns the
// previous count.
int set_torch_threads(int threads);

// LibTorch's default CPU generator state (dropout, randperm, initialisation),
// to be put back after work that draws from it but must not shift a run
// (validation builds models, which draws their initial weights).
std::vector<std::uint8_t> torch_rng_state();
void set_torch_rng_state(const std::vector<std::uint8_t>& state);

}  // namespace datnav::dat
