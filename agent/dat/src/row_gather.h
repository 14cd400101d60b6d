// Row gathers for the DAT modules (internal to datnav_dat).
//
// LibTorch 1.13's index_select backward is an index_add that adds one row at
// a time through tensor views: on TAMSA's taps (every node's three neighbours,
// a few values each) that scatter cost more than the rest of TAMSA's forward
// and backward. gather_rows() copies and adds the rows itself, in the same
// order, so it gives the same values and gradients to the bit.
#pragma once

#include <torch/torch.h>

namespace datnav::dat {

// out[i] = table[index[i]] for a float32 CPU table [N, P] and an int64 index
// [M] with values in 0 .. N - 1: [M, P], differentiable in table (the gradient
// of row n is the sum of the rows of the output gradient that index n, added
// in index order). Other devices and dtypes use index_select.
torch::Tensor gather_rows(const torch::Tensor& table, const torch::Tensor& index);

}  // namespace datnav::dat
