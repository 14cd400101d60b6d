#include "datnav/dat/torch_info.h"

#include <gtest/gtest.h>

namespace datnav::dat {
namespace {

TEST(TorchInfo, LinksAndRuns) {
  EXPECT_EQ(torch_smoke_sum(), 6.0);
  EXPECT_EQ(torch_build_info().rfind("LibTorch 1.", 0), 0u) << torch_build_info();
}

}  // namespace
}  // namespace datnav::dat
