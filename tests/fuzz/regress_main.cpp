// The regression runner of a fuzz harness (normal build, no libFuzzer): feeds
// every file of the folders given on the command line to
// LLVMFuzzerTestOneInput, one by one, so that the seed corpora and every crash
// input kept under tests/fuzz/crashes/ run with ctest. A crashing input ends
// the process (the test fails); missing folders are skipped, empty ones fail
// unless they are crash folders (named "crashes" in their path).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  int inputs = 0;
  for (int a = 1; a < argc; ++a) {
    const fs::path dir = argv[a];
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) {
      if (dir.string().find("crashes") != std::string::npos) continue;
      std::fprintf(stderr, "%s: no such corpus folder\n", dir.c_str());
      return 1;
    }
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir))
      if (entry.is_regular_file()) files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    if (files.empty() && dir.string().find("crashes") == std::string::npos) {
      std::fprintf(stderr, "%s: empty corpus folder\n", dir.c_str());
      return 1;
    }
    for (const auto& file : files) {
      std::ifstream in(file, std::ios::binary);
      const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                    std::istreambuf_iterator<char>());
      if (!in.eof() && in.fail()) {
        std::fprintf(stderr, "%s: cannot be read\n", file.c_str());
        return 1;
      }
      std::fprintf(stderr, "input %s (%zu bytes)\n", file.c_str(), bytes.size());
      LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
      ++inputs;
    }
  }
  std::printf("%d inputs ran without a crash\n", inputs);
  return 0;
}
