// Small helpers for tests that write their own input files.
#pragma once

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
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

// What a forked child reported: its exit code (-1 when a signal killed it,
// `signal` then says which) and what it wrote to `out`.
struct ChildResult {
  int exit_code = -1;
  int signal = 0;
  std::string output;
};

// Runs `body` in a forked child whose files may not grow beyond
// `file_size_limit` bytes (RLIMIT_FSIZE, SIGXFSZ ignored): writes past it fail
// with EFBIG, as on a full disk, without needing root or a small filesystem.
// `body` returns the child's exit code and may append a report to `out`. With
// `run_exit_handlers` the child ends through exit() (atexit handlers, such as
// HDF5's clean-up, run and may crash it), else through _exit().
inline ChildResult run_with_file_size_limit(long file_size_limit,
                                            const std::function<int(std::string& out)>& body,
                                            bool run_exit_handlers = false) {
  int fds[2];
  if (pipe(fds) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{static_cast<rlim_t>(file_size_limit), static_cast<rlim_t>(file_size_limit)};
    setrlimit(RLIMIT_FSIZE, &limit);
    std::string out;
    const int code = body(out);
    for (std::size_t done = 0; done < out.size();) {
      const ssize_t n = write(fds[1], out.data() + done, out.size() - done);
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    close(fds[1]);
    if (run_exit_handlers) std::exit(code);
    _exit(code);
  }
  close(fds[1]);
  ChildResult result;
  char buffer[4096];
  ssize_t n;
  while ((n = read(fds[0], buffer, sizeof buffer)) > 0) result.output.append(buffer, n);
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
  return result;
}

inline std::string file_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline std::string shared_asset(const std::string& name) {
  return std::string(DATNAV_SHARED_DIR) + "/assets/" + name;
}

}  // namespace datnav::testing
