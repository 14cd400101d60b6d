// FNV-1a, the one string and word hash of datnav (keyed draws, run ids,
// content digests, the physics and mesh caches' hash maps).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace datnav {

inline constexpr std::uint64_t kFnvPrime = 1099511628211ull;
// FNV-1a's 64-bit offset basis: content digests (records.h), the sweep cache.
inline constexpr std::uint64_t kFnvBasis = 14695981039346656037ull;
// The basis datnav's keyed draws (keyed_random), run ids and mesh welding have
// hashed from since the first release: FNV-1a's basis with its last digit lost.
// Every seeded episode, frame and run id depends on it, so it stays.
inline constexpr std::uint64_t kKeyHashBasis = 1469598103934665603ull;

// FNV-1a over bytes, from basis h (chain calls to hash several pieces).
constexpr std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t h = kFnvBasis) {
  for (unsigned char c : bytes) h = (h ^ c) * kFnvPrime;
  return h;
}

// FNV-1a over whole 32-bit words (one step per word, not per byte).
template <std::size_t N>
constexpr std::uint64_t fnv1a64_words(const std::array<std::uint32_t, N>& words,
                                      std::uint64_t h = kFnvBasis) {
  for (std::uint32_t w : words) h = (h ^ w) * kFnvPrime;
  return h;
}

}  // namespace datnav
