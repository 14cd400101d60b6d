#include "batched_matmul.h"

#include <dlfcn.h>

#include <cstdlib>
#include <cstring>
#include <map>
#include <optional>

#ifdef DATNAV_HAVE_DNNL
#include <oneapi/dnnl/dnnl.hpp>
#endif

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

// One operand of a batch of products, seen as [b0, b1, rows, cols] floats
// with the strides (in elements) at which it is stored: a Linear's [B, T, NH *
// hd] output seen head by head, a [B * NH, T1, T2] tensor item by item, either
// of them transposed.
struct View {
  std::int64_t dims[4];
  std::int64_t strides[4];
  std::int64_t rows() const { return dims[2]; }
  std::int64_t cols() const { return dims[3]; }
  std::int64_t offset(std::int64_t i0, std::int64_t i1) const {
    return i0 * strides[0] + i1 * strides[1];
  }
};

// Whether BLAS reads the matrix as stored ('N') or transposed ('T'), and its
// leading dimension in the row-major convention of gemm() above.
bool blas_transposed(const View& v) {
  if (v.strides[3] == 1 && (v.rows() == 1 || v.strides[2] >= v.cols())) return false;
  TORCH_CHECK(v.strides[2] == 1, "batched products: an operand with neither unit stride");
  return true;
}
int blas_ld(const View& v) {
  return static_cast<int>(blas_transposed(v) ? std::max(v.strides[3], v.rows())
                                             : std::max(v.strides[2], v.cols()));
}

// out[i0, i1] = alpha x[i0, i1] y[i0, i1] through one sgemm call per item.
void blas_products(const View& x, const float* px, const View& y, const float* py, const View& out,
                   float* po, float alpha) {
  const bool tx = blas_transposed(x), ty = blas_transposed(y);
  const int lx = blas_ld(x), ly = blas_ld(y), lo = blas_ld(out);
  TORCH_CHECK(!blas_transposed(out), "batched products: a transposed output");
  const int m = static_cast<int>(x.rows()), n = static_cast<int>(y.cols()),
            k = static_cast<int>(x.cols());
  for (std::int64_t i0 = 0; i0 < out.dims[0]; ++i0) {
    for (std::int64_t i1 = 0; i1 < out.dims[1]; ++i1) {
      gemm(tx, ty, m, n, k, alpha, px + x.offset(i0, i1), lx, py + y.offset(i0, i1), ly,
           po + out.offset(i0, i1), lo);
    }
  }
}

MatmulPath chosen_path() {
  static const MatmulPath from_env = [] {
    const MatmulPathChoice c = matmul_path_from_env();
    return c.error.empty() ? c.path : MatmulPath::kOneDnn;
  }();
  return from_env;
}
std::optional<MatmulPath>& path_override() {
  static std::optional<MatmulPath> forced;
  return forced;
}

#ifdef DATNAV_HAVE_DNNL
// oneDNN's batched matmul (brgemm kernels on AVX-512 / AVX2): one primitive
// call for a whole batch of products, made once per shape and thread.
struct DnnProduct {
  dnnl::matmul primitive;
  dnnl::memory x, y, out, scratch;
  bool usable = false;  // oneDNN has a JIT kernel for it (no reference loop)
  std::string implementation;
};

struct DnnThread {
  dnnl::engine engine{dnnl::engine::kind::cpu, 0};
  dnnl::stream stream{engine};
  std::map<std::vector<std::int64_t>, DnnProduct> products;
  std::vector<char> scratch;
};

DnnThread& dnn_thread() {
  thread_local DnnThread t;
  return t;
}

dnnl::memory::desc dnn_desc(const View& v) {
  return dnnl::memory::desc(dnnl::memory::dims(v.dims, v.dims + 4), dnnl::memory::data_type::f32,
                            dnnl::memory::dims(v.strides, v.strides + 4));
}

DnnProduct& dnn_product(const View& x, const View& y, const View& out, float alpha) {
  DnnThread& t = dnn_thread();
  std::vector<std::int64_t> key;
  for (const View* v : {&x, &y, &out}) {
    key.insert(key.end(), v->dims, v->dims + 4);
    key.insert(key.end(), v->strides, v->strides + 4);
  }
  std::uint32_t alpha_bits = 0;
  std::memcpy(&alpha_bits, &alpha, sizeof alpha_bits);
  key.push_back(alpha_bits);
  auto [at, added] = t.products.try_emplace(key);
  DnnProduct& p = at->second;
  if (!added) return p;
  try {
    dnnl::primitive_attr attr;
    attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
    if (alpha != 1.0f) attr.set_output_scales(0, {alpha});
    const dnnl::matmul::primitive_desc pd(
        dnnl::matmul::desc(dnn_desc(x), dnn_desc(y), dnn_desc(out)), attr, t.engine);
    p.implementation = pd.impl_info_str();
    p.usable = p.implementation.rfind("ref", 0) != 0;
    p.primitive = dnnl::matmul(pd);
    p.x = dnnl::memory(pd.src_desc(), t.engine, DNNL_MEMORY_NONE);
    p.y = dnnl::memory(pd.weights_desc(), t.engine, DNNL_MEMORY_NONE);
    p.out = dnnl::memory(pd.dst_desc(), t.engine, DNNL_MEMORY_NONE);
    const std::size_t need = pd.scratchpad_desc().get_size();
    if (t.scratch.size() < need + 64) t.scratch.resize(need + 64);
    p.scratch = dnnl::memory(pd.scratchpad_desc(), t.engine, DNNL_MEMORY_NONE);
  } catch (const dnnl::error&) {
    p.usable = false;
  }
  return p;
}

bool dnn_products(const View& x, const float* px, const View& y, const float* py, const View& out,
                  float* po, float alpha) {
  DnnProduct& p = dnn_product(x, y, out, alpha);
  if (!p.usable) return false;
  DnnThread& t = dnn_thread();
  void* scratch = t.scratch.data();
  std::size_t space = t.scratch.size();
  std::align(64, space - 64, scratch, space);
  p.x.set_data_handle(const_cast<float*>(px));
  p.y.set_data_handle(const_cast<float*>(py));
  p.out.set_data_handle(po);
  p.scratch.set_data_handle(scratch);
  p.primitive.execute(t.stream, {{DNNL_ARG_SRC, p.x},
                                 {DNNL_ARG_WEIGHTS, p.y},
                                 {DNNL_ARG_DST, p.out},
                                 {DNNL_ARG_SCRATCHPAD, p.scratch}});
  t.stream.wait();
  return true;
}
#endif

// out[i0, i1] = alpha x[i0, i1] y[i0, i1] for every item: [rows x cols]
// blocks, x's cols = y's rows, none of size 0.
void products(const View& x, const float* px, const View& y, const float* py, const View& out,
              float* po, float alpha) {
#ifdef DATNAV_HAVE_DNNL
  if (matmul_path() == MatmulPath::kOneDnn && dnn_products(x, px, y, py, out, po, alpha)) return;
#endif
  blas_products(x, px, y, py, out, po, alpha);
}

// Item i of a [items, rows, cols] tensor, as stored or transposed.
View items_view(std::int64_t items, std::int64_t rows, std::int64_t cols, bool transposed) {
  const std::int64_t size = rows * cols;
  if (!transposed) return View{{items, 1, rows, cols}, {size, size, cols, 1}};
  return View{{items, 1, cols, rows}, {size, size, 1, cols}};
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
  products(ta ? items_view(items, k, m, true) : items_view(items, m, k, false), a.data_ptr<float>(),
           tb ? items_view(items, n, k, true) : items_view(items, k, n, false), b.data_ptr<float>(),
           items_view(items, m, n, false), c.data_ptr<float>(), alpha);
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

// Head h of agent b of a [B, T, NH * hd] tensor as a [T, hd] block (or its
// transpose, [hd, T]).
View head_view(const HeadShape& s, std::int64_t t, bool transposed) {
  if (!transposed)
    return View{{s.agents, s.heads, t, s.head_dim}, {t * s.width, s.head_dim, s.width, 1}};
  return View{{s.agents, s.heads, s.head_dim, t}, {t * s.width, s.head_dim, 1, s.width}};
}
// Item b * NH + h of a [B * NH, T1, T2] tensor (or its transpose, [T2, T1]).
View scores_view(const HeadShape& s, bool transposed) {
  const std::int64_t item = s.t1 * s.t2;
  if (!transposed) return View{{s.agents, s.heads, s.t1, s.t2}, {s.heads * item, item, s.t2, 1}};
  return View{{s.agents, s.heads, s.t2, s.t1}, {s.heads * item, item, 1, s.t2}};
}
bool empty(const HeadShape& s) {
  return s.agents == 0 || s.head_dim == 0 || s.t1 == 0 || s.t2 == 0;
}
// `into` (an uninitialised tensor that `out` covers) = alpha x y per item, or
// zeros when the product has no terms.
torch::Tensor head_product(torch::Tensor into, const HeadShape& s, const View& x, const float* px,
                           const View& y, const float* py, const View& out, float alpha) {
  if (empty(s)) return into.zero_();
  products(x, px, y, py, out, into.data_ptr<float>(), alpha);
  return into;
}

// scores [B * NH, T1, T2] = alpha q_h k_h^T.
torch::Tensor scores_loop(const torch::Tensor& q, const torch::Tensor& k, const HeadShape& s,
                          float alpha) {
  return head_product(torch::empty({s.agents * s.heads, s.t1, s.t2}, q.options()), s,
                      head_view(s, s.t1, false), q.data_ptr<float>(), head_view(s, s.t2, true),
                      k.data_ptr<float>(), scores_view(s, false), alpha);
}

// out [B, T1, H], head h = a_h v_h.
torch::Tensor values_loop(const torch::Tensor& a, const torch::Tensor& v, const HeadShape& s) {
  return head_product(torch::empty({s.agents, s.t1, s.width}, v.options()), s,
                      scores_view(s, false), a.data_ptr<float>(), head_view(s, s.t2, false),
                      v.data_ptr<float>(), head_view(s, s.t1, false), 1.0f);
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
    torch::Tensor dq, dk;
    // S = alpha Q K^T: dQ = alpha dS K, dK = alpha dS^T Q, per head, in place.
    if (ctx->needs_input_grad(0))
      dq = head_product(torch::empty_like(q), s, scores_view(s, false), ds.data_ptr<float>(),
                        head_view(s, s.t2, false), k.data_ptr<float>(), head_view(s, s.t1, false),
                        alpha);
    if (ctx->needs_input_grad(1))
      dk = head_product(torch::empty_like(k), s, scores_view(s, true), ds.data_ptr<float>(),
                        head_view(s, s.t1, false), q.data_ptr<float>(), head_view(s, s.t2, false),
                        alpha);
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
    torch::Tensor da, dv;
    // O_h = A_h V_h: dA_h = dO_h V_h^T, dV_h = A_h^T dO_h.
    if (ctx->needs_input_grad(0))
      da = head_product(torch::empty_like(a), s, head_view(s, s.t1, false), dout.data_ptr<float>(),
                        head_view(s, s.t2, true), v.data_ptr<float>(), scores_view(s, false), 1.0f);
    if (ctx->needs_input_grad(1))
      dv = head_product(torch::empty_like(v), s, scores_view(s, true), a.data_ptr<float>(),
                        head_view(s, s.t1, false), dout.data_ptr<float>(),
                        head_view(s, s.t2, false), 1.0f);
    return {da, dv, torch::Tensor(), torch::Tensor()};
  }
};

// y [M, N] = x [M, K] W^T (W [N, K]) + b, through products().
struct DenseLinear : torch::autograd::Function<DenseLinear> {
  static View matrix(std::int64_t rows, std::int64_t cols) {
    return View{{1, 1, rows, cols}, {rows * cols, rows * cols, cols, 1}};
  }
  static View transposed(std::int64_t rows, std::int64_t cols) {  // of a stored [cols, rows]
    return View{{1, 1, rows, cols}, {rows * cols, rows * cols, 1, rows}};
  }
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x_in,
                               const torch::Tensor& w_in, const torch::Tensor& bias,
                               bool has_bias) {
    const auto x = x_in.contiguous(), w = w_in.contiguous();
    ctx->save_for_backward({x, w});
    ctx->saved_data["bias"] = has_bias;
    const std::int64_t m = x.size(0), k = x.size(1), n = w.size(0);
    auto y = torch::empty({m, n}, x.options());
    if (m > 0 && n > 0) {
      if (k == 0)
        y.zero_();
      else
        products(matrix(m, k), x.data_ptr<float>(), transposed(k, n), w.data_ptr<float>(),
                 matrix(m, n), y.data_ptr<float>(), 1.0f);
    }
    if (has_bias) y.add_(bias);
    return y;
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const auto &x = saved[0], &w = saved[1];
    const auto dy = grads[0].contiguous();
    const std::int64_t m = x.size(0), k = x.size(1), n = w.size(0);
    const bool some = m > 0 && n > 0 && k > 0;
    torch::Tensor dx, dw, db;
    if (ctx->needs_input_grad(0)) {  // dx [M, K] = dy [M, N] W [N, K]
      dx = some ? torch::empty_like(x) : torch::zeros_like(x);
      if (some)
        products(matrix(m, n), dy.data_ptr<float>(), matrix(n, k), w.data_ptr<float>(),
                 matrix(m, k), dx.data_ptr<float>(), 1.0f);
    }
    if (ctx->needs_input_grad(1)) {  // dW [N, K] = dy^T [N, M] x [M, K]
      dw = some ? torch::empty_like(w) : torch::zeros_like(w);
      if (some)
        products(transposed(n, m), dy.data_ptr<float>(), matrix(m, k), x.data_ptr<float>(),
                 matrix(n, k), dw.data_ptr<float>(), 1.0f);
    }
    if (ctx->saved_data["bias"].toBool() && ctx->needs_input_grad(2)) db = dy.sum(0);
    return {dx, dw, db, torch::Tensor()};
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

torch::Tensor fast_linear(const torch::Tensor& x, const torch::Tensor& weight,
                          const torch::Tensor& bias) {
  TORCH_CHECK(weight.dim() == 2 && x.dim() >= 1 && x.size(-1) == weight.size(1),
              "fast_linear: input ", x.sizes(), " and weight ", weight.sizes());
  const bool dnn =
      matmul_path() == MatmulPath::kOneDnn && native_float_cpu(x, weight) &&
      (!bias.defined() || (bias.device() == torch::kCPU && bias.scalar_type() == torch::kFloat));
  if (!dnn) return torch::nn::functional::linear(x, weight, bias);
  auto sizes = x.sizes().vec();
  sizes.back() = weight.size(0);
  // A Linear without bias passes an empty stand-in (autograd takes no undefined input).
  const bool has_bias = bias.defined();
  const auto y =
      DenseLinear::apply(x.reshape({-1, x.size(-1)}), weight,
                         has_bias ? bias : torch::zeros({0}, weight.options()), has_bias);
  return y.view(sizes);
}

// fast_linear's BLAS path is LibTorch's Linear itself (F::linear, what
// LinearImpl::forward calls).
torch::Tensor FastLinearImpl::forward(const torch::Tensor& input) {
  return fast_linear(input, weight, bias);
}

MatmulPathChoice matmul_path_from_env() {
  MatmulPathChoice choice;
#ifndef DATNAV_HAVE_DNNL
  choice.path = MatmulPath::kBlas;
#endif
  const char* value = std::getenv("DATNAV_MATMUL");
  if (value == nullptr || *value == '\0') return choice;
  if (std::strcmp(value, "blas") == 0) {
    choice.path = MatmulPath::kBlas;
  } else if (std::strcmp(value, "onednn") != 0) {
    choice.error = std::string("\"") + value +
                   "\" is not a matrix product path: expected blas or onednn (the default)";
  }
  return choice;
}

MatmulPath matmul_path() { return path_override().value_or(chosen_path()); }

void set_matmul_path(std::optional<MatmulPath> path) { path_override() = path; }

std::string matmul_path_info() {
#ifdef DATNAV_HAVE_DNNL
  if (matmul_path() == MatmulPath::kOneDnn) {
    // The kernel of the image attention's scores on one agent of 4 heads.
    const HeadShape s{1, 4, 8, 32, 22, 49};
    const DnnProduct& p = dnn_product(head_view(s, s.t1, false), head_view(s, s.t2, true),
                                      scores_view(s, false), 0.5f);
    if (p.usable) return "oneDNN " + p.implementation;
    return "BLAS sgemm (oneDNN has no kernel: " + p.implementation + ")";
  }
#endif
  return "BLAS sgemm";
}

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
