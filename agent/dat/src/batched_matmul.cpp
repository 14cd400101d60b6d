#include "batched_matmul.h"

#include <dlfcn.h>

namespace datnav::dat {
namespace {

// The Fortran interface every BLAS has (OpenBLAS and the reference one), found
// among the libraries LibTorch loaded (blas.cpp explains why nothing links it).
using Sgemm = void (*)(const char* transa, const char* transb, const int* m, const int* n,
                       const int* k, const float* alpha, const float* a, const int* lda,
                       const float* b, const int* ldb, const float* beta, float* c, const int* ldc);

Sgemm sgemm() {
  static const Sgemm found = reinterpret_cast<Sgemm>(dlsym(RTLD_DEFAULT, "sgemm_"));
  return found;
}

// Row-major C = op(A) op(B) through the column-major sgemm: C^T = op(B)^T op(A)^T.
torch::Tensor loop(const torch::Tensor& a_in, const torch::Tensor& b_in, bool ta, bool tb,
                   float alpha) {
  const auto a = a_in.contiguous(), b = b_in.contiguous();
  const auto items = a.size(0);
  const auto m = ta ? a.size(2) : a.size(1), k = ta ? a.size(1) : a.size(2);
  const auto n = tb ? b.size(1) : b.size(2);
  TORCH_CHECK(b.size(0) == items && (tb ? b.size(2) : b.size(1)) == k, "batched_matmul: shapes ",
              a.sizes(), " and ", b.sizes(), " do not multiply");
  auto c = torch::empty({items, m, n}, a.options());
  if (items == 0 || m == 0 || n == 0) return c;
  if (k == 0) return c.zero_();
  const int mi = static_cast<int>(m), ni = static_cast<int>(n), ki = static_cast<int>(k);
  const int lda = ta ? mi : ki, ldb = tb ? ki : ni;
  const float zero = 0.0f;
  const char op_a = ta ? 'T' : 'N', op_b = tb ? 'T' : 'N';
  const float* pa = a.data_ptr<float>();
  const float* pb = b.data_ptr<float>();
  float* pc = c.data_ptr<float>();
  const auto call = sgemm();
  for (std::int64_t i = 0; i < items; ++i) {
    call(&op_b, &op_a, &ni, &mi, &ki, &alpha, pb + i * k * n, &ldb, pa + i * m * k, &lda, &zero,
         pc + i * m * n, &ni);
  }
  return c;
}

struct BatchedMatmul : torch::autograd::Function<BatchedMatmul> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& a,
                               const torch::Tensor& b, bool ta, bool tb, double alpha) {
    ctx->save_for_backward({a, b});
    ctx->saved_data["ta"] = ta;
    ctx->saved_data["tb"] = tb;
    ctx->saved_data["alpha"] = alpha;
    return loop(a, b, ta, tb, static_cast<float>(alpha));
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto& a = saved[0];
    const auto& b = saved[1];
    const bool ta = ctx->saved_data["ta"].toBool(), tb = ctx->saved_data["tb"].toBool();
    const auto alpha = static_cast<float>(ctx->saved_data["alpha"].toDouble());
    const auto& dc = grads[0];
    torch::Tensor da, db;
    // C = alpha op(A) op(B): dop(A) = alpha dC op(B)^T, dop(B) = alpha op(A)^T dC.
    if (ctx->needs_input_grad(0))
      da = ta ? loop(b, dc, tb, true, alpha) : loop(dc, b, false, !tb, alpha);
    if (ctx->needs_input_grad(1))
      db = tb ? loop(dc, a, true, ta, alpha) : loop(a, dc, !ta, false, alpha);
    return {da, db, torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

bool batched_matmul_native() { return sgemm() != nullptr; }

torch::Tensor batched_matmul(const torch::Tensor& a, const torch::Tensor& b, bool transpose_a,
                             bool transpose_b, double alpha) {
  TORCH_CHECK(a.dim() == 3 && b.dim() == 3, "batched_matmul: 3-D tensors, got ", a.sizes(), " and ",
              b.sizes());
  if (!batched_matmul_native() || a.device() != torch::kCPU || b.device() != torch::kCPU ||
      a.scalar_type() != torch::kFloat || b.scalar_type() != torch::kFloat) {
    const auto c =
        torch::matmul(transpose_a ? a.transpose(1, 2) : a, transpose_b ? b.transpose(1, 2) : b);
    return alpha == 1.0 ? c : c * alpha;
  }
  return BatchedMatmul::apply(a, b, transpose_a, transpose_b, alpha);
}

}  // namespace datnav::dat
