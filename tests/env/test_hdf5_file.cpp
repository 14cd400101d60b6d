// The HDF5 layer (sim/env/src/hdf5_file.h): what it writes reads back, and the same
// content gives the same bytes whenever it is written (no object times).
#include "hdf5_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <iterator>

#include "test_files.h"

namespace datnav::hdf5 {
namespace {

std::string bytes_of(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_sample(const std::string& path) {
  auto file = File::create(path);
  ASSERT_TRUE(file.ok()) << file.error().message;
  const std::vector<float> values = {1.5f, -2.0f, 3.25f, 0.0f, 7.0f, 8.5f};
  ASSERT_TRUE(file->write<float>("features", {2, 3}, values.data(), {1, 3}, 4).ok());
  ASSERT_TRUE(file->set_attribute("spec", "cell-colour").ok());
  ASSERT_TRUE(file->close().ok());
}

TEST(Hdf5File, WhatIsWrittenReadsBack) {
  const auto dir = testing::temp_folder();
  write_sample((dir / "a.h5").string());
  auto file = File::open((dir / "a.h5").string());
  ASSERT_TRUE(file.ok()) << file.error().message;
  std::vector<hsize_t> shape;
  auto values = file->read<float>("features", {}, &shape);
  ASSERT_TRUE(values.ok()) << values.error().message;
  EXPECT_EQ(shape, (std::vector<hsize_t>{2, 3}));
  EXPECT_EQ(*values, (std::vector<float>{1.5f, -2.0f, 3.25f, 0.0f, 7.0f, 8.5f}));
  EXPECT_EQ(*file->attribute("spec"), "cell-colour");
  EXPECT_FALSE(file->read<float>("features", {3, 2}).ok());  // another shape: refused
}

TEST(Hdf5File, TheSameContentGivesTheSameBytesAtAnotherTime) {
  const auto dir = testing::temp_folder();
  write_sample((dir / "a.h5").string());
  sleep(2);  // HDF5's object times have a resolution of one second
  write_sample((dir / "b.h5").string());
  const auto a = bytes_of(dir / "a.h5"), b = bytes_of(dir / "b.h5");
  ASSERT_FALSE(a.empty());
  EXPECT_TRUE(a == b) << "the files differ: object times are tracked";
}

}  // namespace
}  // namespace datnav::hdf5
