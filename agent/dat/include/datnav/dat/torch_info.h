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

// The BLAS that LibTorch's CPU matrix products call, found at run time: for
// OpenBLAS its build string and threading, e.g. "OpenBLAS 0.3.21 DYNAMIC_ARCH
// NO_AFFINITY Haswell MAX_THREADS=64 (pthreads, 1 thread)". OpenBLAS's thread
// pools are set to one thread on first use unless OPENBLAS_NUM_THREADS is set.
std::string blas_info();

// What multiplies the DAT modules' batched products (the image attention's
// heads, the TAMSA aggregation), e.g. "oneDNN brg:avx512_core" (the default)
// or "BLAS sgemm" (DATNAV_MATMUL=blas, or a build without oneDNN).
std::string batched_products_info();

// True when that BLAS is not safe for concurrent callers (a sequential
// OpenBLAS built without locking, such as Debian's libopenblas0-serial): then
// datnav runs one agent step or image-encoder forward at a time in the process,
// so that results stay right and the same whatever the number of workers.
bool blas_calls_serialised();

// What datnav prints to stderr once, on first use, when blas_calls_serialised():
// the BLAS, the consequence and the remedy; "" otherwise.
std::string blas_warning();

// LibTorch's intra-op thread count (the process-wide setting); returns the
// previous count.
int set_torch_threads(int threads);
// Sets LibTorch's thread count for its lifetime and puts the previous one back.
class ScopedTorchThreads {
 public:
  explicit ScopedTorchThreads(int threads) : previous_(set_torch_threads(threads)) {}
  ~ScopedTorchThreads() { set_torch_threads(previous_); }
  ScopedTorchThreads(const ScopedTorchThreads&) = delete;
  ScopedTorchThreads& operator=(const ScopedTorchThreads&) = delete;

 private:
  int previous_;
};

// LibTorch's default CPU generator state (dropout, randperm, initialisation),
// to be put back after work that draws from it but must not shift a run
// (validation builds models, which draws their initial weights).
std::vector<std::uint8_t> torch_rng_state();
void set_torch_rng_state(const std::vector<std::uint8_t>& state);

}  // namespace datnav::dat
