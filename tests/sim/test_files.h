// Small helpers for tests that write their own input files.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace datnav::testing {

// A fresh empty folder under the system temp dir, unique per test and per
// process (ctest runs tests of one binary as parallel processes, and two
// checkouts may run their suites at the same time).
inline std::filesystem::path temp_folder() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const auto dir = std::filesystem::temp_directory_path() /
                   (std::string("datnav_") + info->test_suite_name() + "_" + info->name() + "_" +
                    std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline void write_file(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

// A unit cube OBJ (0..1 on every axis) with a red MTL material.
inline void write_cube_obj(const std::filesystem::path& dir, const std::string& stem = "cube") {
  write_file(dir / (stem + ".mtl"), "newmtl red\nKd 1 0 0\n");
  write_file(dir / (stem + ".obj"),
             "mtllib " + stem +
                 ".mtl\nusemtl red\n"
                 "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                 "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 4 8 7 3\nf 1 5 8 4\nf 2 3 7 6\n");
}

inline std::string shared_asset(const std::string& name) {
  return std::string(DATNAV_SHARED_DIR) + "/assets/" + name;
}

}  // namespace datnav::testing
