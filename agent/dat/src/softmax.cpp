#include "softmax.h"

#include <ATen/Parallel.h>

#include <cstdlib>
#include <random>
#include <string_view>

#ifdef DATNAV_SOFTMAX_AVX2
#include "softmax_avx2.h"
#endif

namespace datnav::dat {
namespace {

#ifdef DATNAV_SOFTMAX_AVX2

// Rows in [begin, end) of an [rows, n] problem per task: about 32 k floats each.
template <typename Rows>
void over_rows(std::int64_t rows, std::int64_t n, const Rows& rows_fn) {
  const std::int64_t grain = std::max<std::int64_t>(1, 32768 / std::max<std::int64_t>(n, 1));
  at::parallel_for(0, rows, grain, rows_fn);
}

torch::Tensor forward_rows(const torch::Tensor& x) {
  const auto n = x.size(-1);
  auto out = torch::empty_like(x, torch::MemoryFormat::Contiguous);
  const float* in = x.data_ptr<float>();
  float* o = out.data_ptr<float>();
  over_rows(x.numel() / n, n, [&](std::int64_t begin, std::int64_t end) {
    detail::softmax_rows_avx2(in + begin * n, o + begin * n, end - begin, n);
  });
  return out;
}

torch::Tensor backward_rows(const torch::Tensor& grad, const torch::Tensor& out) {
  const auto n = out.size(-1);
  auto grad_in = torch::empty_like(out, torch::MemoryFormat::Contiguous);
  const float* g = grad.data_ptr<float>();
  const float* y = out.data_ptr<float>();
  float* gi = grad_in.data_ptr<float>();
  over_rows(out.numel() / n, n, [&](std::int64_t begin, std::int64_t end) {
    detail::softmax_backward_rows_avx2(g + begin * n, y + begin * n, gi + begin * n, end - begin,
                                       n);
  });
  return grad_in;
}

// Whether the rows above give LibTorch's bits here: probe rows of several
// widths (the attention's 49 among them) and scales, from a generator of their
// own (the global one is the training's and is not touched).
bool rows_match_libtorch() {
  std::mt19937 random(20261225);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  for (std::int64_t n : {1, 3, 7, 8, 9, 16, 22, 49, 64, 70}) {
    for (float scale : {0.05f, 1.0f, 8.0f}) {
      auto x = torch::empty({64, n}), g = torch::empty({64, n});
      for (auto* t : {&x, &g}) {
        float* p = t->data_ptr<float>();
        for (std::int64_t i = 0; i < t->numel(); ++i) p[i] = scale * normal(random);
      }
      const auto ours = forward_rows(x), theirs = torch::softmax(x, -1);
      if (!torch::equal(ours, theirs)) return false;
      const auto grad_ours = backward_rows(g, theirs);
      const auto grad_theirs = at::_softmax_backward_data(g, theirs, 1, torch::kFloat);
      if (!torch::equal(grad_ours, grad_theirs)) return false;
    }
  }
  return true;
}

bool decide() {
  const char* choice = std::getenv("DATNAV_SOFTMAX");
  if (choice != nullptr && std::string_view(choice) == "torch") return false;
  if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) return false;
  torch::NoGradGuard no_grad;
  return rows_match_libtorch();
}

struct SoftmaxLastDim : torch::autograd::Function<SoftmaxLastDim> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x) {
    auto out = forward_rows(x.contiguous());
    ctx->save_for_backward({out});
    return out;
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto out = ctx->get_saved_variables()[0];
    return {backward_rows(grads[0].contiguous(), out)};
  }
};

#else

bool decide() { return false; }

#endif

}  // namespace

bool softmax_rows_are_ours() {
  static const bool ours = decide();
  return ours;
}

torch::Tensor softmax_last_dim(const torch::Tensor& x) {
#ifdef DATNAV_SOFTMAX_AVX2
  if (x.device().is_cpu() && x.scalar_type() == torch::kFloat && x.dim() >= 1 && x.size(-1) > 0 &&
      x.numel() > 0 && softmax_rows_are_ours())
    return SoftmaxLastDim::apply(x);
#endif
  return torch::softmax(x, -1);
}

}  // namespace datnav::dat
