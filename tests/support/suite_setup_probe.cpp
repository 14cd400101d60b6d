// Not a test of datnav: an executable that tests/support/check_suite_setup.cmake
// runs to show that a failed SetUpTestSuite fails (and is not reported as
// skipped) and that GTEST_SKIP() still skips. Run with --gtest_filter.

#include <gtest/gtest.h>

namespace {

struct BrokenSetUp : testing::Test {
  static void SetUpTestSuite() { FAIL() << "the suite's set-up broke"; }
};

TEST_F(BrokenSetUp, Test) { SUCCEED(); }

TEST(Skipping, Test) { GTEST_SKIP() << "a reason to skip"; }

}  // namespace
