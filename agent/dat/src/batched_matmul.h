// Batched matrix products for the DAT modules (internal to datnav_dat).
//
// LibTorch 1.13's CPU bmm multiplies a batch of small matrices one item at a
// time through select() views and resolve_conj() (three tensor objects and a
// matmul dispatch per item): on the cpu preset's image attention (4 heads x
// 22 rows x 49 cells per agent) those per-item calls were most of a PPO
// update. batched_matmul() calls the BLAS sgemm once per item on raw
// pointers, forward and backward, and gives the same products.
#pragma once

#include <torch/torch.h>

namespace datnav::dat {

// C[i] = alpha op(A[i]) op(B[i]) for every i of the leading dimension: a
// [N, m, k] (or [N, k, m] with transpose_a), b [N, k, n] (or [N, n, k] with
// transpose_b), float32 on the CPU; returns [N, m, n], differentiable in a
// and b. Other devices and dtypes, or a BLAS without sgemm_, fall back to
// torch::matmul.
torch::Tensor batched_matmul(const torch::Tensor& a, const torch::Tensor& b,
                             bool transpose_a = false, bool transpose_b = false,
                             double alpha = 1.0);

// Multi-head attention products that read and write the heads in place: a
// [B, T, NH * hd] tensor holds head h of agent b in columns h * hd .. h * hd +
// hd - 1 (what a Linear gives), so no split or merge copies are made, forward
// or backward. Each item is the same sgemm call as batched_matmul's on the
// split heads, so the products are the same to the bit.
//
// head_scores: alpha q_{b,h} k_{b,h}^T for every agent b and head h:
// q [B, T1, H], k [B, T2, H] -> [B * NH, T1, T2] (item b * NH + h).
torch::Tensor head_scores(const torch::Tensor& q, const torch::Tensor& k, int heads,
                          double alpha = 1.0);
// head_values: a_{b,h} v_{b,h} written to head h's columns: a [B * NH, T1,
// T2], v [B, T2, H] -> [B, T1, H].
torch::Tensor head_values(const torch::Tensor& a, const torch::Tensor& v, int heads);

// Whether batched_matmul runs its own loop (false: it is torch::matmul).
bool batched_matmul_native();

}  // namespace datnav::dat
