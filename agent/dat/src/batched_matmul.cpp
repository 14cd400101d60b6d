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

// Row-major C [m x n] = alpha op(A) op(B), each stored with its own row stride
// (lda, ldb, ldc: elements between rows, as stored), through the column-major
// sgemm: C^T = op(B)^T op(A)^T.
void gemm(bool ta, bool tb, int m, int n, int k, float alpha, const float* a, int lda,
          const float* b, int ldb, float* c, int ldc) {
  const float zero = 0.0f;
  const char op_a = ta ? 'T' : 'N', op_b = tb ? 'T' : 'N';
  sgemm()(&op_b, &op_a, &n, &m, &k, &alpha, b, &ldb, a, &lda, &zero, c, &ldc);
}

// Row-major C = alpha op(A) op(B) for every item of [items, ., .] tensors.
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
  const float* pa = a.data_ptr<float>();
  const float* pb = b.data_ptr<float>();
  float* pc = c.data_ptr<float>();
  for (std::int64_t i = 0; i < items; ++i) {
    gemm(ta, tb, mi, ni, ki, alpha, pa + i * m * k, lda, pb + i * k * n, ldb, pc + i * m * n, ni);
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

// The sizes of a head-wise product, checked, and where its blocks start.
struct HeadShape {
  std::int64_t agents, heads, head_dim, width, t1, t2;
  // Head h of agent b in a [B, rows, NH * hd] tensor (rows: t1 or t2).
  std::int64_t head(std::int64_t b, std::int64_t rows, std::int64_t h) const {
    return b * rows * width + h * head_dim;
  }
  // Item b * NH + h of a [B * NH, T1, T2] tensor.
  std::int64_t item(std::int64_t i) const { return i * t1 * t2; }
};

HeadShape head_shape(const torch::Tensor& x, const torch::Tensor& y, int heads, bool x_is_scores) {
  // x: q [B, T1, H] (scores) or a [B * NH, T1, T2] (values); y: [B, T2, H].
  TORCH_CHECK(x.dim() == 3 && y.dim() == 3 && heads > 0 && y.size(2) % heads == 0,
              "head products: shapes ", x.sizes(), " and ", y.sizes(), " with ", heads, " heads");
  HeadShape s{y.size(0), heads, y.size(2) / heads, y.size(2), x.size(1), y.size(1)};
  if (x_is_scores) {
    TORCH_CHECK(x.size(0) == s.agents && x.size(2) == s.width, "head_scores: shapes ", x.sizes(),
                " and ", y.sizes(), " do not multiply");
  } else {
    TORCH_CHECK(x.size(0) == s.agents * heads && x.size(2) == s.t2, "head_values: shapes ",
                x.sizes(), " and ", y.sizes(), " do not multiply");
  }
  return s;
}

// One product per agent b and head h: gemm(offset of b's head h in a [B, T1, H]
// tensor, the same in a [B, T2, H] tensor, offset of item b * NH + h in a
// [B * NH, T1, T2] tensor), with the sizes as sgemm takes them (T1, T2, hd, H).
template <class F>
void for_each_head(const HeadShape& s, F gemm_at) {
  const int t1 = static_cast<int>(s.t1), t2 = static_cast<int>(s.t2),
            hd = static_cast<int>(s.head_dim), w = static_cast<int>(s.width);
  for (std::int64_t b = 0; b < s.agents; ++b) {
    for (std::int64_t h = 0; h < s.heads; ++h) {
      gemm_at(s.head(b, s.t1, h), s.head(b, s.t2, h), s.item(b * s.heads + h), t1, t2, hd, w);
    }
  }
}

// scores [B * NH, T1, T2] = alpha q_h k_h^T.
torch::Tensor scores_loop(const torch::Tensor& q, const torch::Tensor& k, const HeadShape& s,
                          float alpha) {
  auto out = torch::empty({s.agents * s.heads, s.t1, s.t2}, q.options());
  const float *pq = q.data_ptr<float>(), *pk = k.data_ptr<float>();
  float* po = out.data_ptr<float>();
  for_each_head(s, [&](auto at1, auto at2, auto item, int t1, int t2, int hd, int w) {
    gemm(false, true, t1, t2, hd, alpha, pq + at1, w, pk + at2, w, po + item, t2);
  });
  return out;
}

// out [B, T1, H], head h = a_h v_h.
torch::Tensor values_loop(const torch::Tensor& a, const torch::Tensor& v, const HeadShape& s) {
  auto out = torch::empty({s.agents, s.t1, s.width}, v.options());
  const float *pa = a.data_ptr<float>(), *pv = v.data_ptr<float>();
  float* po = out.data_ptr<float>();
  for_each_head(s, [&](auto at1, auto at2, auto item, int t1, int t2, int hd, int w) {
    gemm(false, false, t1, hd, t2, 1.0f, pa + item, t2, pv + at2, w, po + at1, w);
  });
  return out;
}

struct HeadScores : torch::autograd::Function<HeadScores> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& q_in,
                               const torch::Tensor& k_in, std::int64_t heads, double alpha) {
    const auto q = q_in.contiguous(), k = k_in.contiguous();
    ctx->save_for_backward({q, k});
    ctx->saved_data["heads"] = heads;
    ctx->saved_data["alpha"] = alpha;
    return scores_loop(q, k, head_shape(q, k, static_cast<int>(heads), true),
                       static_cast<float>(alpha));
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto &q = saved[0], &k = saved[1];
    const auto s = head_shape(q, k, static_cast<int>(ctx->saved_data["heads"].toInt()), true);
    const auto alpha = static_cast<float>(ctx->saved_data["alpha"].toDouble());
    const auto ds = grads[0].contiguous();
    const float *pq = q.data_ptr<float>(), *pk = k.data_ptr<float>(), *pd = ds.data_ptr<float>();
    torch::Tensor dq, dk;
    // S = alpha Q K^T: dQ = alpha dS K, dK = alpha dS^T Q, per head, in place.
    if (ctx->needs_input_grad(0)) {
      dq = torch::empty_like(q);
      float* out = dq.data_ptr<float>();
      for_each_head(s, [&](auto at1, auto at2, auto item, int t1, int t2, int hd, int w) {
        gemm(false, false, t1, hd, t2, alpha, pd + item, t2, pk + at2, w, out + at1, w);
      });
    }
    if (ctx->needs_input_grad(1)) {
      dk = torch::empty_like(k);
      float* out = dk.data_ptr<float>();
      for_each_head(s, [&](auto at1, auto at2, auto item, int t1, int t2, int hd, int w) {
        gemm(true, false, t2, hd, t1, alpha, pd + item, t2, pq + at1, w, out + at2, w);
      });
    }
    return {dq, dk, torch::Tensor(), torch::Tensor()};
  }
};

struct HeadValues : torch::autograd::Function<HeadValues> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& a_in,
                               const torch::Tensor& v_in, std::int64_t heads) {
    const auto a = a_in.contiguous(), v = v_in.contiguous();
    ctx->save_for_backward({a, v});
    ctx->saved_data["heads"] = heads;
    return values_loop(a, v, head_shape(a, v, static_cast<int>(heads), false));
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto &a = saved[0], &v = saved[1];
    const auto s = head_shape(a, v, static_cast<int>(ctx->saved_data["heads"].toInt()), false);
    const auto dout = grads[0].contiguous();
    const float *pa = a.data_ptr<float>(), *pv = v.data_ptr<float>(), *pd = dout.data_ptr<float>();
    torch::Tensor da, dv;
    // O_h = A_h V_h: dA_h = dO_h V_h^T, dV_h = A_h^T dO_h.
    if (ctx->needs_input_grad(0)) {
      da = torch::empty_like(a);
      float* out = da.data_ptr<float>();
      for_each_head(s, [&](auto at1, auto at2, auto item, int t1, int t2, int hd, int w) {
        gemm(false, true, t1, t2, hd, 1.0f, pd + at1, w, pv + at2, w, out + item, t2);
      });
    }
    if (ctx->needs_input_grad(1)) {
      dv = torch::empty_like(v);
      float* out = dv.data_ptr<float>();
      for_each_head(s, [&](auto at1, auto at2, auto item, int t1, int t2, int hd, int w) {
        gemm(true, false, t2, hd, t1, 1.0f, pa + item, t2, pd + at1, w, out + at2, w);
      });
    }
    return {da, dv, torch::Tensor()};
  }
};

bool native_float_cpu(const torch::Tensor& a, const torch::Tensor& b) {
  return sgemm() != nullptr && a.device() == torch::kCPU && b.device() == torch::kCPU &&
         a.scalar_type() == torch::kFloat && b.scalar_type() == torch::kFloat;
}

// [B, T, NH * hd] -> [B * NH, T, hd], a copy (the fallback's layout).
torch::Tensor split_heads(const torch::Tensor& x, int heads) {
  const auto b = x.size(0), t = x.size(1), hd = x.size(2) / heads;
  return x.view({b, t, heads, hd}).transpose(1, 2).reshape({b * heads, t, hd});
}

}  // namespace

torch::Tensor head_scores(const torch::Tensor& q, const torch::Tensor& k, int heads, double alpha) {
  head_shape(q, k, heads, true);
  if (!native_float_cpu(q, k)) {
    return batched_matmul(split_heads(q, heads), split_heads(k, heads), false, true, alpha);
  }
  return HeadScores::apply(q, k, static_cast<std::int64_t>(heads), alpha);
}

torch::Tensor head_values(const torch::Tensor& a, const torch::Tensor& v, int heads) {
  const auto s = head_shape(a, v, heads, false);
  if (!native_float_cpu(a, v)) {
    return batched_matmul(a, split_heads(v, heads))
        .view({s.agents, heads, s.t1, s.head_dim})
        .transpose(1, 2)
        .reshape({s.agents, s.t1, s.width});
  }
  return HeadValues::apply(a, v, static_cast<std::int64_t>(heads));
}

bool batched_matmul_native() { return sgemm() != nullptr; }

torch::Tensor batched_matmul(const torch::Tensor& a, const torch::Tensor& b, bool transpose_a,
                             bool transpose_b, double alpha) {
  TORCH_CHECK(a.dim() == 3 && b.dim() == 3, "batched_matmul: 3-D tensors, got ", a.sizes(), " and ",
              b.sizes());
  if (!native_float_cpu(a, b)) {
    const auto c =
        torch::matmul(transpose_a ? a.transpose(1, 2) : a, transpose_b ? b.transpose(1, 2) : b);
    return alpha == 1.0 ? c : c * alpha;
  }
  return BatchedMatmul::apply(a, b, transpose_a, transpose_b, alpha);
}

}  // namespace datnav::dat
