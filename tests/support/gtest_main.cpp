// main() of every datnav test executable: GoogleTest's own, plus one rule.
//
// When a suite's SetUpTestSuite fails, GoogleTest prints "[  SKIPPED ]" for
// each of its tests and exits 1, and ctest (whose GoogleTest discovery counts
// any "[  SKIPPED ]" as a skip, whatever the exit status) reported the failure
// as skipped tests. Here such a test stops the executable at its start, with
// a message and exit status 1, before anything says "skipped": ctest counts
// it as failed.
//
// And the folder a test made with temp_folder() (test_files.h) is removed
// when the test ends without failing; a failed test's folder stays for a
// look at what it wrote.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace {

class SuiteSetUpFailureIsAFailure : public testing::EmptyTestEventListener {
  void OnTestStart(const testing::TestInfo& test) override {
    const testing::TestSuite* suite = testing::UnitTest::GetInstance()->current_test_suite();
    if (!suite || !suite->ad_hoc_test_result().Failed()) return;
    std::fprintf(stderr,
                 "[  FAILED  ] %s.%s: the set-up of test suite %s failed (above), so its tests "
                 "fail\n",
                 test.test_suite_name(), test.name(), test.test_suite_name());
    std::fflush(nullptr);
    std::_Exit(1);
  }
};

class RemovePassedTestFolders : public testing::EmptyTestEventListener {
  void OnTestEnd(const testing::TestInfo& test) override {
    if (test.result()->Failed()) return;
    // The name temp_folder() gives this test's folder.
    const auto dir = std::filesystem::temp_directory_path() /
                     (std::string("datnav_") + test.test_suite_name() + "_" + test.name() + "_" +
                      std::to_string(getpid()));
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  // After the default printer, which has printed "[ RUN      ]" by then.
  testing::UnitTest::GetInstance()->listeners().Append(new SuiteSetUpFailureIsAFailure);
  testing::UnitTest::GetInstance()->listeners().Append(new RemovePassedTestFolders);
  return RUN_ALL_TESTS();
}
