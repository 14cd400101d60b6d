// The BLAS behind LibTorch's CPU matrix products, as datnav_dat uses it
// (internal to datnav_dat; the public part is in torch_info.h).
#pragma once

#include <mutex>

namespace datnav::dat {

// Held around every LibTorch computation that can run beside another thread's
// (an agent's step, an image encoder's forward): locked when the BLAS is not
// safe for concurrent callers (blas_calls_serialised()), empty otherwise. The
// first call also sets up the BLAS (see blas_info()).
std::unique_lock<std::mutex> lock_blas_if_unsafe();

}  // namespace datnav::dat
