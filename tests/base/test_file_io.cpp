#include "datnav/base/file_io.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "test_files.h"

namespace datnav {
namespace {

namespace fs = std::filesystem;
using testing::file_text;
using testing::run_with_file_size_limit;
using testing::temp_folder;

TEST(FileIo, AtomicWriteReplacesTheFileAndLeavesNoTemporary) {
  const fs::path dir = temp_folder();
  const std::string path = (dir / "a.txt").string();
  ASSERT_TRUE(write_file_atomic(path, "first\n").ok());
  ASSERT_TRUE(write_file_atomic(path, "second\n").ok());
  EXPECT_EQ(file_text(path), "second\n");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(FileIo, AtomicWriteOnAFullDiskKeepsTheOldFileAndNamesIt) {
  const fs::path dir = temp_folder();
  const std::string path = (dir / "table.md").string();
  ASSERT_TRUE(write_file_atomic(path, "old\n").ok());
  const auto child = run_with_file_size_limit(1000, [&](std::string& out) {
    auto written = write_file_atomic(path, std::string(5000, 'x'));
    if (written) return 0;
    out = written.error().message;
    return 1;
  });
  EXPECT_EQ(child.exit_code, 1);
  EXPECT_NE(child.output.find(path), std::string::npos) << child.output;
  EXPECT_NE(child.output.find("disk full"), std::string::npos) << child.output;
  EXPECT_EQ(file_text(path), "old\n");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(FileIo, AtomicWriteIntoAMissingFolderFails) {
  const fs::path dir = temp_folder();
  auto written = write_file_atomic((dir / "no" / "x.txt").string(), "x");
  ASSERT_FALSE(written.ok());
  EXPECT_NE(written.error().message.find("No such file or directory"), std::string::npos);
}

TEST(FileIo, AppendKeepsCompleteAppendsOnlyWhenTheDiskFills) {
  const fs::path dir = temp_folder();
  const std::string path = (dir / "r.jsonl").string();
  const auto child = run_with_file_size_limit(100, [&](std::string& out) {
    auto file = AppendFile::open(path);
    if (!file) return 2;
    for (int i = 0; i < 100; ++i) {
      auto ok = file->append("0123456789abcdefghijklmnopqrstuvwxyz\n");  // 37 bytes
      if (!ok) {
        out = ok.error().message;
        return 1;
      }
    }
    return 0;
  });
  EXPECT_EQ(child.exit_code, 1);
  EXPECT_NE(child.output.find("disk full"), std::string::npos) << child.output;
  EXPECT_NE(child.output.find(path), std::string::npos) << child.output;
  // Two whole lines fit in 100 bytes; the torn third one was cut off again.
  EXPECT_EQ(file_text(path).size(), 74u);
}

TEST(FileIo, ASecondWriterOfTheSameFileIsRefused) {
  const fs::path dir = temp_folder();
  const std::string path = (dir / "r.jsonl").string();
  auto first = AppendFile::open(path);
  ASSERT_TRUE(first.ok());
  // flock locks belong to the open file description: a second open is refused.
  auto second = AppendFile::open(path);
  ASSERT_FALSE(second.ok());
  EXPECT_NE(second.error().message.find("another process"), std::string::npos);
  ASSERT_TRUE(first->close().ok());
  EXPECT_TRUE(AppendFile::open(path).ok());
}

TEST(FileIo, AppendToAFolderIsRefusedClearly) {
  const fs::path dir = temp_folder();
  auto file = AppendFile::open(dir.string());
  ASSERT_FALSE(file.ok());
  EXPECT_NE(file.error().message.find("not a regular file"), std::string::npos);
}

TEST(FileIo, DiskFullIsSaidInWords) {
  EXPECT_NE(describe_errno(ENOSPC).find("disk full"), std::string::npos);
  EXPECT_NE(describe_errno(EFBIG).find("disk full"), std::string::npos);
  EXPECT_EQ(describe_errno(ENOENT).find("disk full"), std::string::npos);
}

// Shipped models: $DATNAV_MODELS first (':'-separated, empty entries
// skipped), then the source tree's models/; names with a path are refused.
TEST(FileIo, FindModelFileLooksInDatnavModelsFirst) {
  const auto dir = testing::temp_folder();
  std::ofstream(dir / "detector-cpu.pt") << "not the shipped one";
  ASSERT_EQ(setenv("DATNAV_MODELS", ("::/nonexistent:" + dir.string()).c_str(), 1), 0);
  auto found = find_model_file("detector-cpu");
  ASSERT_TRUE(found) << found.error().message;
  EXPECT_EQ(std::filesystem::path(*found), dir / "detector-cpu.pt");
  unsetenv("DATNAV_MODELS");
  auto source = find_model_file("detector-cpu");
  ASSERT_TRUE(source) << source.error().message;
  EXPECT_EQ(std::filesystem::path(*source),
            std::filesystem::path(DATNAV_SOURCE_DIR) / "models" / "detector-cpu.pt");
  auto missing = find_model_file("no-such-model");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("no-such-model.pt' not found"), std::string::npos)
      << missing.error().message;
  EXPECT_FALSE(find_model_file("../etc/passwd"));
  EXPECT_FALSE(find_model_file(""));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace datnav
