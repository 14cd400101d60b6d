// libFuzzer harness: a state cache's cache.json through parse_state_cache_meta()
// (the part of read_state_cache() that reads text; the HDF5 files have
// readers of their own). graph.json is written for the authors' code and is
// never parsed by datnav, so it has no harness.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "datnav/env/state_cache.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string file = "fuzz/cache.json";
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto meta = datnav::parse_state_cache_meta(text, file);
  if (!meta) {
    if (meta.error().message.rfind(file + ": ", 0) != 0)
      datnav::fuzz::invariant_failed("a cache.json error does not start with the file");
    return 0;
  }
  const datnav::StateCache& c = meta->cache;
  if (meta->states < 1) datnav::fuzz::invariant_failed("a cache without states was accepted");
  if (!c.protocol.validate().empty())
    datnav::fuzz::invariant_failed("an inconsistent protocol was accepted");
  if (c.render_size < 0 || c.image_size < 0 || c.feature_size < 0)
    datnav::fuzz::invariant_failed("a negative size was accepted");
  for (const auto& o : c.objects) {
    if (!o.centre.allFinite()) datnav::fuzz::invariant_failed("a non-finite centre was accepted");
  }
  return 0;
}
