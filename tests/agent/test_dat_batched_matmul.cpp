// batched_matmul against LibTorch's matmul (an independent implementation):
// products and gradients for every transpose combination and edge shapes.
#include "batched_matmul.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include "conv_stack.h"
#include "datnav/dat/model.h"
#include "datnav/dat/torch_info.h"

namespace datnav::dat {
namespace {

// op(A) op(B) with LibTorch's own products, for reference.
torch::Tensor reference(const torch::Tensor& a, const torch::Tensor& b, bool ta, bool tb) {
  return torch::matmul(ta ? a.transpose(1, 2) : a, tb ? b.transpose(1, 2) : b);
}

TEST(BatchedMatmul, TheLoopIsWhatRunsHere) {
  // Debian's LibTorch loads libblas.so.3, which has sgemm_: the fast path must
  // be the one these tests check, not the fallback.
  EXPECT_TRUE(batched_matmul_native());
}

TEST(BatchedMatmul, ProductsAndGradientsEqualMatmulForEveryTranspose) {
  torch::manual_seed(3);
  const std::int64_t n = 7, m = 5, k = 9, p = 4;
  for (const bool ta : {false, true}) {
    for (const bool tb : {false, true}) {
      auto a = (ta ? torch::randn({n, k, m}) : torch::randn({n, m, k})).requires_grad_();
      auto b = (tb ? torch::randn({n, p, k}) : torch::randn({n, k, p})).requires_grad_();
      auto a2 = a.detach().clone().requires_grad_(), b2 = b.detach().clone().requires_grad_();
      const auto mine = batched_matmul(a, b, ta, tb);
      const auto want = reference(a2, b2, ta, tb);
      ASSERT_EQ(mine.sizes(), want.sizes());
      EXPECT_TRUE(torch::allclose(mine, want, 1e-5, 1e-6)) << ta << tb;
      const auto weights = torch::randn(want.sizes());
      (mine * weights).sum().backward();
      (want * weights).sum().backward();
      EXPECT_TRUE(torch::allclose(a.grad(), a2.grad(), 1e-5, 1e-6)) << ta << tb;
      EXPECT_TRUE(torch::allclose(b.grad(), b2.grad(), 1e-5, 1e-6)) << ta << tb;
    }
  }
}

TEST(BatchedMatmul, AlphaScalesTheProductAndItsGradients) {
  torch::manual_seed(5);
  auto a = torch::randn({3, 4, 5}).requires_grad_(), b = torch::randn({3, 6, 5}).requires_grad_();
  auto a2 = a.detach().clone().requires_grad_(), b2 = b.detach().clone().requires_grad_();
  const auto mine = batched_matmul(a, b, false, true, 0.25);
  const auto want = torch::matmul(a2, b2.transpose(1, 2)) * 0.25;
  EXPECT_TRUE(torch::allclose(mine, want, 1e-5, 1e-6));
  mine.pow(2).sum().backward();
  want.pow(2).sum().backward();
  EXPECT_TRUE(torch::allclose(a.grad(), a2.grad(), 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(b.grad(), b2.grad(), 1e-5, 1e-6));
}

TEST(BatchedMatmul, HandWorkedProduct) {
  // [[1, 2], [3, 4]] x [[5], [6]] = [[17], [39]]; the second item doubles A.
  const auto a = torch::tensor({1.0f, 2.0f, 3.0f, 4.0f, 2.0f, 4.0f, 6.0f, 8.0f}).view({2, 2, 2});
  const auto b = torch::tensor({5.0f, 6.0f, 5.0f, 6.0f}).view({2, 2, 1});
  const auto c = batched_matmul(a, b);
  EXPECT_EQ(c.view({-1})[0].item<float>(), 17.0f);
  EXPECT_EQ(c.view({-1})[1].item<float>(), 39.0f);
  EXPECT_EQ(c.view({-1})[2].item<float>(), 34.0f);
  EXPECT_EQ(c.view({-1})[3].item<float>(), 78.0f);
}

TEST(BatchedMatmul, NonContiguousInputsAndEmptyShapes) {
  torch::manual_seed(4);
  const auto a = torch::randn({3, 6, 4}).transpose(1, 2);  // [3, 4, 6], not contiguous
  const auto b = torch::randn({3, 6, 2});
  EXPECT_TRUE(torch::allclose(batched_matmul(a, b), torch::matmul(a, b), 1e-5, 1e-6));
  EXPECT_EQ(batched_matmul(torch::randn({0, 2, 3}), torch::randn({0, 3, 4})).sizes(),
            (std::vector<std::int64_t>{0, 2, 4}));
  const auto zero_k = batched_matmul(torch::randn({2, 3, 0}), torch::randn({2, 0, 4}));
  EXPECT_EQ(zero_k.abs().sum().item<float>(), 0.0f);
  EXPECT_EQ(zero_k.sizes(), (std::vector<std::int64_t>{2, 3, 4}));
}

TEST(BatchedMatmul, OtherDtypesFallBackToMatmul) {
  const auto a = torch::randn({2, 3, 4}, torch::kDouble),
             b = torch::randn({2, 4, 5}, torch::kDouble);
  EXPECT_TRUE(torch::equal(batched_matmul(a, b), torch::matmul(a, b)));
}

TEST(BatchedMatmul, ShapesThatDoNotMultiplyAreRefused) {
  EXPECT_THROW(batched_matmul(torch::randn({2, 3, 4}), torch::randn({2, 5, 6})), c10::Error);
  EXPECT_THROW(batched_matmul(torch::randn({2, 3, 4}), torch::randn({3, 4, 6})), c10::Error);
  EXPECT_THROW(batched_matmul(torch::randn({3, 4}), torch::randn({4, 6})), c10::Error);
}

// The heads split into items of their own, as the image attention did before
// head_scores / head_values: [B, T, NH * hd] -> [B * NH, T, hd].
torch::Tensor split(const torch::Tensor& x, int heads) {
  const auto b = x.size(0), t = x.size(1), hd = x.size(2) / heads;
  return x.view({b, t, heads, hd}).transpose(1, 2).reshape({b * heads, t, hd});
}

// Forces a product path for the life of a scope.
class ScopedPath {
 public:
  explicit ScopedPath(MatmulPath path) { set_matmul_path(path); }
  ~ScopedPath() { set_matmul_path(std::nullopt); }
  ScopedPath(const ScopedPath&) = delete;
  ScopedPath& operator=(const ScopedPath&) = delete;
};

// On the BLAS path each head's product is the sgemm call of the split heads'
// product, so the two agree to the bit.
TEST(HeadProducts, EqualTheSplitHeadsProductsToTheBitWithTheirGradients) {
  const ScopedPath blas(MatmulPath::kBlas);
  torch::manual_seed(6);
  const int agents = 5, heads = 4, hd = 3, t1 = 7, t2 = 9;
  auto q = torch::randn({agents, t1, heads * hd}).requires_grad_();
  auto k = torch::randn({agents, t2, heads * hd}).requires_grad_();
  auto v = torch::randn({agents, t2, heads * hd}).requires_grad_();
  auto q2 = q.detach().clone().requires_grad_(), k2 = k.detach().clone().requires_grad_(),
       v2 = v.detach().clone().requires_grad_();
  const auto scores = head_scores(q, k, heads, 0.3);
  const auto want_scores = batched_matmul(split(q2, heads), split(k2, heads), false, true, 0.3);
  ASSERT_EQ(scores.sizes(), (std::vector<std::int64_t>{agents * heads, t1, t2}));
  EXPECT_TRUE(torch::equal(scores, want_scores));
  const auto a = torch::softmax(scores, -1), a2 = torch::softmax(want_scores, -1);
  const auto out = head_values(a, v, heads);
  const auto want = batched_matmul(a2, split(v2, heads))
                        .view({agents, heads, t1, hd})
                        .transpose(1, 2)
                        .reshape({agents, t1, heads * hd});
  ASSERT_EQ(out.sizes(), want.sizes());
  EXPECT_TRUE(torch::equal(out, want));
  const auto weights = torch::randn(want.sizes());
  (out * weights).sum().backward();
  (want * weights).sum().backward();
  EXPECT_TRUE(torch::equal(q.grad(), q2.grad()));
  EXPECT_TRUE(torch::equal(k.grad(), k2.grad()));
  EXPECT_TRUE(torch::equal(v.grad(), v2.grad()));
  // And against LibTorch's own products (an independent implementation).
  const auto reference =
      torch::matmul(split(q.detach(), heads), split(k.detach(), heads).transpose(1, 2)) * 0.3;
  EXPECT_TRUE(torch::allclose(scores, reference, 1e-5, 1e-6));
}

TEST(HeadProducts, HandWorkedHeads) {
  // One agent, two heads of width 1: q = [[1, 2]], k = [[3, 4], [5, 6]]:
  // head 0 scores 1*3, 1*5; head 1 scores 2*4, 2*6.
  const auto q = torch::tensor({1.0f, 2.0f}).view({1, 1, 2});
  const auto k = torch::tensor({3.0f, 4.0f, 5.0f, 6.0f}).view({1, 2, 2});
  const auto s = head_scores(q, k, 2);
  EXPECT_TRUE(torch::equal(s, torch::tensor({3.0f, 5.0f, 8.0f, 12.0f}).view({2, 1, 2})));
  // Values: head 0 takes column 0 of v, head 1 column 1; weights [1, 0] and [0, 1].
  const auto a = torch::tensor({1.0f, 0.0f, 0.0f, 1.0f}).view({2, 1, 2});
  const auto out = head_values(a, k, 2);
  EXPECT_TRUE(torch::equal(out, torch::tensor({3.0f, 6.0f}).view({1, 1, 2})));
}

TEST(HeadProducts, OtherDtypesFallBackAndBadShapesAreRefused) {
  const auto q = torch::randn({2, 3, 4}, torch::kDouble),
             k = torch::randn({2, 5, 4}, torch::kDouble);
  EXPECT_TRUE(torch::allclose(head_scores(q, k, 2),
                              torch::matmul(split(q, 2), split(k, 2).transpose(1, 2))));
  EXPECT_THROW(head_scores(torch::randn({2, 3, 4}), torch::randn({2, 5, 6}), 2), c10::Error);
  EXPECT_THROW(head_scores(torch::randn({2, 3, 4}), torch::randn({2, 5, 4}), 3), c10::Error);
  EXPECT_THROW(head_values(torch::randn({4, 3, 5}), torch::randn({2, 6, 4}), 2), c10::Error);
}

// The image attention's products and gradients of one PPO minibatch, on the
// path in use or forced: scores, values and the three inputs' gradients.
struct AttentionProducts {
  torch::Tensor scores, values, dq, dk, dv;
};
AttentionProducts attention_products(std::int64_t agents, int heads, std::int64_t hd,
                                     std::int64_t t1, std::int64_t t2, std::uint64_t seed) {
  torch::manual_seed(seed);
  auto q = torch::randn({agents, t1, heads * hd}).requires_grad_();
  auto k = torch::randn({agents, t2, heads * hd}).requires_grad_();
  auto v = torch::randn({agents, t2, heads * hd}).requires_grad_();
  const auto scores = head_scores(q, k, heads, 1.0 / std::sqrt(32.0));
  const auto values = head_values(torch::softmax(scores, -1), v, heads);
  (values * torch::randn(values.sizes())).sum().backward();
  return {scores.detach(), values.detach(), q.grad(), k.grad(), v.grad()};
}

// Largest difference over the largest magnitude of `want`.
double relative_error(const torch::Tensor& got, const torch::Tensor& want) {
  return (got - want).abs().max().item<double>() / want.abs().max().item<double>();
}

// oneDNN's batched matmul is what runs where datnav has oneDNN, and it gives
// the BLAS path's products and gradients to float rounding: the cpu preset's
// attention (4 heads of 8, 22 rows, 49 cells), odd sizes, one head, one agent.
TEST(HeadProducts, OneDnnGivesTheBlasProductsAndGradients) {
  if (!conv_stack_available()) GTEST_SKIP() << "this build has no oneDNN";
  EXPECT_EQ(matmul_path(), MatmulPath::kOneDnn);
  EXPECT_EQ(batched_products_info().rfind("oneDNN ", 0), 0u) << batched_products_info();
  struct Shape {
    std::int64_t agents;
    int heads;
    std::int64_t hd, t1, t2;
  };
  for (const Shape& sh : {Shape{64, 4, 8, 22, 49}, Shape{5, 3, 5, 7, 11}, Shape{3, 1, 16, 2, 9},
                          Shape{1, 2, 1, 1, 3}}) {
    AttentionProducts dnn, blas;
    {
      const ScopedPath path(MatmulPath::kOneDnn);
      dnn = attention_products(sh.agents, sh.heads, sh.hd, sh.t1, sh.t2, 11);
    }
    {
      const ScopedPath path(MatmulPath::kBlas);
      blas = attention_products(sh.agents, sh.heads, sh.hd, sh.t1, sh.t2, 11);
    }
    const std::string what = std::to_string(sh.agents) + "x" + std::to_string(sh.heads) + "x" +
                             std::to_string(sh.hd) + "x" + std::to_string(sh.t1) + "x" +
                             std::to_string(sh.t2);
    EXPECT_LT(relative_error(dnn.scores, blas.scores), 1e-6) << what;
    EXPECT_LT(relative_error(dnn.values, blas.values), 1e-6) << what;
    EXPECT_LT(relative_error(dnn.dq, blas.dq), 1e-5) << what;
    EXPECT_LT(relative_error(dnn.dk, blas.dk), 1e-5) << what;
    EXPECT_LT(relative_error(dnn.dv, blas.dv), 1e-5) << what;
    // And against LibTorch's own products (independent of both).
    torch::manual_seed(11);
    const auto q = torch::randn({sh.agents, sh.t1, sh.heads * sh.hd});
    const auto k = torch::randn({sh.agents, sh.t2, sh.heads * sh.hd});
    const auto want =
        torch::matmul(split(q, sh.heads), split(k, sh.heads).transpose(1, 2)) / std::sqrt(32.0);
    EXPECT_LT(relative_error(dnn.scores, want), 1e-6) << what;
  }
}

// A product that is wrong is seen: the check above can fail.
TEST(HeadProducts, AWrongProductIsSeen) {
  const auto a = attention_products(8, 4, 8, 22, 49, 11);
  const auto b = attention_products(8, 4, 8, 22, 49, 12);
  EXPECT_GT(relative_error(a.scores, b.scores), 0.1);
  EXPECT_GT(relative_error(a.scores * (1 + 1e-5), a.scores), 1e-6);
}

// batched_matmul on oneDNN: every transpose, against the BLAS path.
TEST(BatchedMatmul, OneDnnGivesTheBlasProductsForEveryTranspose) {
  if (!conv_stack_available()) GTEST_SKIP() << "this build has no oneDNN";
  torch::manual_seed(4);
  const std::int64_t n = 33, m = 27, k = 6, p = 19;
  for (const bool ta : {false, true}) {
    for (const bool tb : {false, true}) {
      const auto a = ta ? torch::randn({n, k, m}) : torch::randn({n, m, k});
      const auto b = tb ? torch::randn({n, p, k}) : torch::randn({n, k, p});
      torch::Tensor dnn, blas;
      {
        const ScopedPath path(MatmulPath::kOneDnn);
        dnn = batched_matmul(a, b, ta, tb, 0.7);
      }
      {
        const ScopedPath path(MatmulPath::kBlas);
        blas = batched_matmul(a, b, ta, tb, 0.7);
      }
      EXPECT_LT(relative_error(dnn, blas), 1e-6) << ta << tb;
    }
  }
}

// The bits of oneDNN's products do not depend on LibTorch's (OpenMP's) thread
// count: a training gives the same run on one core or two.
TEST(HeadProducts, OneDnnBitsDoNotDependOnTheThreadCount) {
  if (!conv_stack_available()) GTEST_SKIP() << "this build has no oneDNN";
  const ScopedPath path(MatmulPath::kOneDnn);
  AttentionProducts one, two;
  {
    const ScopedTorchThreads threads(1);
    one = attention_products(128, 4, 8, 22, 49, 5);
  }
  {
    const ScopedTorchThreads threads(2);
    two = attention_products(128, 4, 8, 22, 49, 5);
  }
  EXPECT_TRUE(torch::equal(one.scores, two.scores));
  EXPECT_TRUE(torch::equal(one.values, two.values));
  EXPECT_TRUE(torch::equal(one.dq, two.dq));
  EXPECT_TRUE(torch::equal(one.dk, two.dk));
  EXPECT_TRUE(torch::equal(one.dv, two.dv));
}

// DATNAV_MATMUL: unset and "onednn" give oneDNN, "blas" BLAS; anything else is
// refused, and a model is not made with it.
TEST(MatmulPathFromEnv, ReadsTheVariableAndRefusesOtherValues) {
  const char* before = std::getenv("DATNAV_MATMUL");
  const std::string saved = before ? before : "";
  const MatmulPath built = conv_stack_available() ? MatmulPath::kOneDnn : MatmulPath::kBlas;
  unsetenv("DATNAV_MATMUL");
  EXPECT_EQ(matmul_path_from_env().path, built);
  EXPECT_TRUE(matmul_path_from_env().error.empty());
  setenv("DATNAV_MATMUL", "blas", 1);
  EXPECT_EQ(matmul_path_from_env().path, MatmulPath::kBlas);
  setenv("DATNAV_MATMUL", "onednn", 1);
  EXPECT_TRUE(matmul_path_from_env().error.empty());
  setenv("DATNAV_MATMUL", "mkl", 1);
  EXPECT_EQ(matmul_path_from_env().error,
            "\"mkl\" is not a matrix product path: expected blas or onednn (the default)");
  auto config = variant_config("cpu", "dat");
  ASSERT_TRUE(config.ok());
  auto model = DatModel::create(*config, 1);
  ASSERT_FALSE(model.ok());
  EXPECT_NE(model.error().message.find("DATNAV_MATMUL"), std::string::npos)
      << model.error().message;
  if (before)
    setenv("DATNAV_MATMUL", saved.c_str(), 1);
  else
    unsetenv("DATNAV_MATMUL");
}

// FastLinear: the Linear's parameters and names; on BLAS LibTorch's Linear to
// the bit; on oneDNN its outputs and gradients to float rounding, with and
// without a bias, on 2-D and 3-D inputs (the image attention's [B, 22, E]).
TEST(FastLinear, GivesLinearsOutputsAndGradients) {
  for (const bool bias : {true, false}) {
    for (const auto& shape : {std::vector<std::int64_t>{300, 37}, {16, 22, 37}, {1, 37}}) {
      torch::manual_seed(8);
      FastLinear fast(torch::nn::LinearOptions(37, 29).bias(bias));
      torch::nn::Linear plain(torch::nn::LinearOptions(37, 29).bias(bias));
      {
        torch::NoGradGuard no_grad;
        plain->weight.copy_(fast->weight);
        if (bias) plain->bias.copy_(fast->bias);
      }
      std::vector<std::string> names, plain_names;
      for (const auto& p : fast->named_parameters()) names.push_back(p.key());
      for (const auto& p : plain->named_parameters()) plain_names.push_back(p.key());
      EXPECT_EQ(names, plain_names);
      const auto x = torch::randn(shape);
      const auto weights = torch::randn(plain(x).sizes());
      auto run = [&](torch::nn::Module& m, auto&& f) {
        m.zero_grad();
        auto xi = x.clone().requires_grad_();
        const auto y = f(xi);
        (y * weights).sum().backward();
        return std::make_tuple(y.detach(), xi.grad());
      };
      const auto [want, want_dx] = run(*plain, [&](const torch::Tensor& xi) { return plain(xi); });
      const auto want_dw = plain->weight.grad().clone();
      const std::string what = std::string(bias ? "bias " : "no bias ") + std::to_string(shape[0]);
      {
        const ScopedPath path(MatmulPath::kBlas);
        const auto [y, dx] = run(*fast, [&](const torch::Tensor& xi) { return fast(xi); });
        EXPECT_TRUE(torch::equal(y, want)) << what;
        EXPECT_TRUE(torch::equal(dx, want_dx)) << what;
        EXPECT_TRUE(torch::equal(fast->weight.grad(), want_dw)) << what;
      }
      if (!conv_stack_available()) continue;
      const ScopedPath path(MatmulPath::kOneDnn);
      const auto [y, dx] = run(*fast, [&](const torch::Tensor& xi) { return fast(xi); });
      ASSERT_EQ(y.sizes(), want.sizes()) << what;
      EXPECT_LT(relative_error(y, want), 1e-6) << what;
      EXPECT_LT(relative_error(dx, want_dx), 1e-6) << what;
      EXPECT_LT(relative_error(fast->weight.grad(), want_dw), 1e-5) << what;
      if (bias) {
        EXPECT_LT(relative_error(fast->bias.grad(), plain->bias.grad()), 1e-6) << what;
      }
      EXPECT_EQ(fast->bias.defined(), bias);
    }
  }
}

}  // namespace
}  // namespace datnav::dat
