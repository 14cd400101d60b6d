// batched_matmul against LibTorch's matmul (an independent implementation):
// products and gradients for every transpose combination and edge shapes.
#include "batched_matmul.h"

#include <gtest/gtest.h>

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

TEST(HeadProducts, EqualTheSplitHeadsProductsToTheBitWithTheirGradients) {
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

}  // namespace
}  // namespace datnav::dat
