// softmax_last_dim (agent/dat/src/softmax.h): LibTorch's softmax over the last
// dimension, forward and backward, to the bit.
#include "softmax.h"

#include <gtest/gtest.h>

#include <limits>

namespace datnav::dat {
namespace {

// Equal to the bit, NaN where the other is NaN.
bool same_bits(const torch::Tensor& a, const torch::Tensor& b) {
  if (a.sizes() != b.sizes()) return false;
  return ((a == b) | (a.isnan() & b.isnan())).all().item<bool>();
}

// Whether these rows go through softmax.cpp's own kernel on this machine;
// elsewhere softmax_last_dim is torch::softmax itself and the comparisons
// below hold trivially.
void say_which() {
  if (!softmax_rows_are_ours())
    std::cout << "[ note ] LibTorch's softmax runs here (no AVX2 + FMA, no SLEEF in the "
                 "build, or LibTorch runs another kernel than the one mirrored)\n";
}

TEST(Softmax, ForwardEqualsLibTorchToTheBitForEveryRowWidth) {
  say_which();
  torch::manual_seed(3);
  for (int n = 1; n <= 70; ++n) {
    for (double scale : {0.01, 1.0, 6.0, 40.0}) {
      const auto x = torch::randn({500, n}) * scale;
      ASSERT_TRUE(same_bits(softmax_last_dim(x), torch::softmax(x, -1)))
          << "width " << n << " scale " << scale;
    }
  }
}

TEST(Softmax, TheAttentionsShapeInfinitiesAndAStridedInputGiveLibTorchsBits) {
  torch::manual_seed(4);
  auto x = torch::randn({64 * 4, 22, 49}) * 3;  // [B * NH, 22 rows, 49 cells]
  EXPECT_TRUE(same_bits(softmax_last_dim(x), torch::softmax(x, -1)));
  const float inf = std::numeric_limits<float>::infinity();
  x.index_put_({torch::rand(x.sizes()) < 0.1}, -inf);
  x[0][0].fill_(-inf);  // a row of -inf: NaN in both
  x[0][1][5] = inf;
  x[0][2][7] = std::numeric_limits<float>::quiet_NaN();
  const auto y = softmax_last_dim(x);
  EXPECT_TRUE(same_bits(y, torch::softmax(x, -1)));
  EXPECT_TRUE(y[0][0].isnan().all().item<bool>());
  const auto strided = torch::randn({49, 300}).t();  // rows of 49, not contiguous
  EXPECT_TRUE(same_bits(softmax_last_dim(strided), torch::softmax(strided, -1)));
}

TEST(Softmax, GradientsEqualLibTorchsToTheBit) {
  torch::manual_seed(5);
  for (int n : {1, 5, 8, 13, 22, 49, 64, 67}) {
    const auto data = torch::randn({300, n}) * 2;
    const auto weight = torch::randn({300, n});
    auto a = data.clone().requires_grad_(true), b = data.clone().requires_grad_(true);
    (softmax_last_dim(a) * weight).sum().backward();
    (torch::softmax(b, -1) * weight).sum().backward();
    ASSERT_TRUE(same_bits(a.grad(), b.grad())) << "width " << n;
  }
}

// The comparison can tell rows apart that differ in their last bits: the
// same softmax divided by the sum instead of multiplied by its reciprocal
// (what LibTorch does) is not LibTorch's.
TEST(Softmax, TheComparisonSeesALastBitDifference) {
  torch::manual_seed(6);
  const auto x = torch::randn({2000, 49}) * 3;
  const auto e = torch::exp(x - std::get<0>(x.max(-1, true)));
  const auto divided = e / e.sum(-1, true);
  EXPECT_FALSE(same_bits(divided, torch::softmax(x, -1)));
  EXPECT_TRUE(torch::allclose(divided, torch::softmax(x, -1), 1e-5, 1e-7));
}

}  // namespace
}  // namespace datnav::dat
