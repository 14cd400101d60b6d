// The one counter-based mixing function behind every seeded draw in datnav
// (visibility samples, detector noise, agents, the scene generator): SplitMix64,
// identical on every platform and independent of std:: distributions, so a
// draw depends only on its key, never on thread or call order.
#pragma once

#include <cstdint>

namespace datnav {

constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace datnav
