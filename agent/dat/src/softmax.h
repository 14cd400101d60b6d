// Internal (LibTorch): the softmax over the last dimension that the image
// attention takes over its 49 cells (about a sixth of a DAT training's time
// in LibTorch's kernel, docs/dat.md).
#pragma once

#include <torch/torch.h>

namespace datnav::dat {

// torch::softmax(x, -1), forward and backward, with the same values to the
// bit. Where this build has softmax_avx2.cpp and the CPU runs LibTorch's AVX2
// kernel, the rows are computed by the former, about 2.4 times faster forward
// and 2 times backward; whether it gives LibTorch's bits is checked once, on
// probe rows, at the first call, and LibTorch's own softmax is used where it
// does not (or where DATNAV_SOFTMAX=torch is set). Other dtypes and devices
// go to torch::softmax.
torch::Tensor softmax_last_dim(const torch::Tensor& x);

// Whether softmax_last_dim() computes the rows itself in this process.
bool softmax_rows_are_ours();

}  // namespace datnav::dat
