// gather_rows against LibTorch's index_select (an independent implementation):
// values and gradients to the bit, repeated indices, hand-worked rows, refusals.
#include "row_gather.h"

#include <gtest/gtest.h>

namespace datnav::dat {
namespace {

TEST(RowGather, EqualsIndexSelectToTheBitWithItsGradient) {
  torch::manual_seed(8);
  auto table = torch::randn({11, 3}).requires_grad_();
  auto table2 = table.detach().clone().requires_grad_();
  // Repeated rows (TAMSA's taps share neighbours and the zero row), any order.
  const auto index = torch::randint(0, 11, {40}, torch::kInt64);
  const auto mine = gather_rows(table, index), want = table2.index_select(0, index);
  ASSERT_EQ(mine.sizes(), want.sizes());
  EXPECT_TRUE(torch::equal(mine, want));
  const auto weights = torch::randn(want.sizes());
  (mine * weights).sum().backward();
  (want * weights).sum().backward();
  EXPECT_TRUE(torch::equal(table.grad(), table2.grad()));
}

TEST(RowGather, HandWorkedRowsAndGradient) {
  // table rows [1, 2], [3, 4], [5, 6]; pick 2, 0, 2.
  auto table = torch::tensor({1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f}).view({3, 2}).requires_grad_();
  const auto out = gather_rows(table, torch::tensor({2, 0, 2}, torch::kInt64));
  EXPECT_TRUE(torch::equal(out, torch::tensor({5.0f, 6.0f, 1.0f, 2.0f, 5.0f, 6.0f}).view({3, 2})));
  // d(sum of out * [[1, 1], [10, 10], [100, 100]]): row 0 gets 10, row 1 nothing, row 2 101.
  (out * torch::tensor({1.0f, 1.0f, 10.0f, 10.0f, 100.0f, 100.0f}).view({3, 2})).sum().backward();
  EXPECT_TRUE(torch::equal(table.grad(),
                           torch::tensor({10.0f, 10.0f, 0.0f, 0.0f, 101.0f, 101.0f}).view({3, 2})));
}

TEST(RowGather, OutOfRangeIndicesAndBadShapesAreRefused) {
  const auto table = torch::randn({4, 2});
  EXPECT_THROW(gather_rows(table, torch::tensor({0, 4}, torch::kInt64)), c10::Error);
  EXPECT_THROW(gather_rows(table, torch::tensor({-1}, torch::kInt64)), c10::Error);
  EXPECT_THROW(gather_rows(torch::randn({4}), torch::tensor({0}, torch::kInt64)), c10::Error);
  EXPECT_EQ(gather_rows(table, torch::empty({0}, torch::kInt64)).sizes(),
            (std::vector<std::int64_t>{0, 2}));
  // Another dtype takes index_select.
  const auto d = torch::randn({4, 2}, torch::kDouble);
  EXPECT_TRUE(torch::equal(gather_rows(d, torch::tensor({1, 3}, torch::kInt64)),
                           d.index_select(0, torch::tensor({1, 3}, torch::kInt64))));
}

}  // namespace
}  // namespace datnav::dat
