// Batched matrix products for the DAT modules (internal to datnav_dat).
//
// LibTorch 1.13's CPU bmm multiplies a batch of small matrices one item at a
// time through select() views and resolve_conj() (three tensor objects and a
// matmul dispatch per item): on the cpu preset's image attention (4 heads x
// 22 rows x 49 cells per agent) those per-item calls were most of a PPO
// update. These products run a whole batch through one oneDNN matmul
// primitive (its brgemm kernels, made once per shape and thread), forward and
// backward; DATNAV_MATMUL=blas calls the BLAS sgemm once per item on raw
// pointers instead, the products of the records committed before stop 40
// (docs/dat.md, "Training speed"). The two paths agree to float rounding.
#pragma once

#include <torch/torch.h>

#include <optional>
#include <string>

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

// A torch::nn::Linear (the same options, parameters and names) whose forward
// and backward products take matmul_path(): on oneDNN, x W^T, dy W and dy^T x
// are each one oneDNN matmul; on BLAS (or off the CPU, or not float32) it is
// LibTorch's own Linear, to the bit.
class FastLinearImpl : public torch::nn::LinearImpl {
 public:
  using torch::nn::LinearImpl::LinearImpl;
  torch::Tensor forward(const torch::Tensor& input);
};
TORCH_MODULE(FastLinear);

// y = x W^T + b for x [..., in], W [out, in], b [out] (undefined: none), with
// its gradients, on matmul_path() (what FastLinear runs).
torch::Tensor fast_linear(const torch::Tensor& x, const torch::Tensor& weight,
                          const torch::Tensor& bias);

// Whether batched_matmul runs its own loop (false: it is torch::matmul).
bool batched_matmul_native();

// Which code multiplies the items: oneDNN's batched matmul (the default where
// datnav was built with libdnnl-dev; a shape oneDNN has no kernel for goes to
// BLAS) or one BLAS sgemm call per item.
enum class MatmulPath { kBlas, kOneDnn };
struct MatmulPathChoice {
  MatmulPath path = MatmulPath::kOneDnn;
  std::string error;  // non-empty: DATNAV_MATMUL holds neither "blas" nor "onednn"
};
// DATNAV_MATMUL: unset or "onednn" (kOneDnn; kBlas in a build without
// oneDNN), "blas" (kBlas); anything else is refused with a message naming the
// variable (DatModel::create and load say it).
MatmulPathChoice matmul_path_from_env();
// The path in use: set_matmul_path's, else the environment's (read once).
MatmulPath matmul_path();
// Tests and benchmarks: force a path (nullopt: the environment's again).
void set_matmul_path(std::optional<MatmulPath> path);
// "oneDNN brg:avx512_core" or "BLAS sgemm", for machine.txt and `version`.
std::string matmul_path_info();

}  // namespace datnav::dat
