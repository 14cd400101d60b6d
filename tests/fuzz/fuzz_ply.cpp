// libFuzzer harness: PLY bytes through import_mesh(), which checks the header
// (check_ply_header) before assimp reads the file. Under libFuzzer the forked
// isolation of assimp is off: forking every input would be slow and would
// hide assimp's coverage from the fuzzer, so a hang or abort inside assimp
// that the header check lets through shows up as a finding. The regression
// runner (DATNAV_FUZZ_REGRESSION) keeps it on, as datnav does: there every
// kept input, including those that abort assimp, must give an error.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "datnav/sim/mesh_import.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // A new name for every input: the isolation probes each file once per
  // process, keyed by path, size and modification time (which two quick
  // writes of one size can share).
  static unsigned long count = 0;
  const std::string file =
      datnav::fuzz::write_input("mesh-" + std::to_string(count++) + ".ply", data, size);
  datnav::ImportOptions options;
#ifdef DATNAV_FUZZ_REGRESSION
  options.isolate = true;
#else
  options.isolate = false;
#endif
  auto model = datnav::import_mesh(file, options);
  if (!model) {
    if (model.error().message.find(file) == std::string::npos)
      datnav::fuzz::invariant_failed("a mesh import error does not name the file");
  }
  std::remove(file.c_str());
  return 0;
}
