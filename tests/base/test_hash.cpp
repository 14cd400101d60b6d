// datnav/base/hash.h against FNV-1a's published test vectors and values
// computed independently (Python's integers, by hand).
#include "datnav/base/hash.h"

#include <gtest/gtest.h>

namespace datnav {
namespace {

TEST(Hash, Fnv1aTestVectors) {
  // The reference vectors of the FNV-1a 64-bit hash (draft-eastlake-fnv).
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(fnv1a64("foobar"), 0x85944171f73967e8ull);
  // Chained pieces hash like their concatenation.
  EXPECT_EQ(fnv1a64("bar", fnv1a64("foo")), fnv1a64("foobar"));
}

TEST(Hash, KeyBasisIsDatnavsOwn) {
  // Every keyed draw hashes from this basis; a change would move every episode.
  EXPECT_EQ(kKeyHashBasis, 1469598103934665603ull);
  EXPECT_EQ(fnv1a64("", kKeyHashBasis), kKeyHashBasis);
  EXPECT_EQ(fnv1a64("datnav", kKeyHashBasis), 0x9dc00a48478fe5adull);  // Python, by hand
}

TEST(Hash, WordsAreOneStepEach) {
  EXPECT_EQ(fnv1a64_words(std::array<std::uint32_t, 3>{1, 2, 3}), 0xd0aa6218672cf5abull);
  static_assert(fnv1a64_words(std::array<std::uint32_t, 0>{}) == kFnvBasis);
}

}  // namespace
}  // namespace datnav
