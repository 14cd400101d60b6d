// libFuzzer harness: PLY bytes through import_mesh(), which checks the header
// (check_ply_header) before assimp reads the file. Under libFuzzer the forked
// isolation of assimp is off: forking every input would be slow and would
// hide assimp's coverage from the fuzzer, so a hang or abort inside assimp
// that the header check lets through shows up as a finding. The regression
// runner (DATNAV_FUZZ_REGRESSION) imports every kept input both ways, in this
// process and isolated as datnav does, and the two must agree: the inputs that
// once aborted or crashed assimp (crashes/ply) must give the same one-line
// error in-process now.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "datnav/assets/mesh_import.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // A new name for every input: the isolation probes each file once per
  // process, keyed by path, size and modification time (which two quick
  // writes of one size can share).
  static unsigned long count = 0;
  const std::string file =
      datnav::fuzz::write_input("mesh-" + std::to_string(count++) + ".ply", data, size);
  datnav::ImportOptions options;
  options.isolate = false;
  auto model = datnav::import_mesh(file, options);
  if (!model) {
    if (model.error().message.find(file) == std::string::npos)
      datnav::fuzz::invariant_failed("a mesh import error does not name the file");
    if (model.error().message.find('\n') != std::string::npos)
      datnav::fuzz::invariant_failed("a mesh import error is more than one line");
  }
#ifdef DATNAV_FUZZ_REGRESSION
  options.isolate = true;
  auto isolated = datnav::import_mesh(file, options);
  if (isolated.ok() != model.ok() ||
      (!model && isolated.error().message != model.error().message)) {
    std::fprintf(stderr, "in-process: %s\nisolated:   %s\n",
                 model ? "ok" : model.error().message.c_str(),
                 isolated ? "ok" : isolated.error().message.c_str());
    datnav::fuzz::invariant_failed("the isolated import disagrees with the in-process one");
  }
#endif
  std::remove(file.c_str());
  return 0;
}
