// Internal: softmax.cpp's AVX2 rows (softmax_avx2.cpp, built with -mavx2 -mfma
// -ffp-contract=off).
#pragma once

#include <cstdint>

namespace datnav::dat::detail {

// out[r, :] = softmax(in[r, :]) for `rows` contiguous rows of n floats, in the
// order of operations of LibTorch 1.13's AVX2 softmax over the last dimension.
// Only for CPUs with AVX2 and FMA; in and out may be the same.
void softmax_rows_avx2(const float* in, float* out, std::int64_t rows, std::int64_t n);
// The gradient of those rows: grad_in = (grad - sum(grad * out)) * out, row by
// row, in the order of LibTorch's `_vec_host_softmax_backward_lastdim`.
void softmax_backward_rows_avx2(const float* grad, const float* out, float* grad_in,
                                std::int64_t rows, std::int64_t n);

}  // namespace datnav::dat::detail
