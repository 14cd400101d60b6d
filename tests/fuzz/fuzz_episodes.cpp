// libFuzzer harness: episode files (plain or gzip JSON) through read_episodes().
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <set>
#include <string>

#include "datnav/eval/episodes.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string file = datnav::fuzz::write_input("episodes.json", data, size);
  auto episodes = datnav::read_episodes(file);
  if (!episodes) {
    if (episodes.error().message.find(file) == std::string::npos)
      datnav::fuzz::invariant_failed("an episode file error does not name the file");
    return 0;
  }
  if (episodes->empty()) datnav::fuzz::invariant_failed("an empty episode list was accepted");
  std::set<std::string> ids;
  for (const auto& e : *episodes) {
    if (!ids.insert(e.episode_id).second)
      datnav::fuzz::invariant_failed("a duplicate episode_id was accepted");
    if (e.optimal_actions < 1) datnav::fuzz::invariant_failed("optimal_actions < 1 was accepted");
    if (!std::isfinite(e.start_x) || !std::isfinite(e.start_z) ||
        !std::isfinite(e.geodesic_distance))
      datnav::fuzz::invariant_failed("a non-finite start or distance was accepted");
  }
  return 0;
}
