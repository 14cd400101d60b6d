// keep_freed_memory(): large blocks come from the heap and stay there when freed.
#include "datnav/base/heap.h"

#include <gtest/gtest.h>
#include <malloc.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstddef>
#include <cstdlib>
#include <cstring>

namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kOwnAllocator = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer)
constexpr bool kOwnAllocator = true;
#else
constexpr bool kOwnAllocator = false;
#endif
#else
constexpr bool kOwnAllocator = false;
#endif

long minor_faults() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_minflt;
}

// Allocates and touches every page; returns the bytes glibc had mapped for
// blocks of their own (mmap) while the block was live.
std::size_t touch_block(std::size_t bytes) {
  char* p = static_cast<char*>(std::malloc(bytes));
  EXPECT_NE(p, nullptr);
  if (!p) return 0;
  std::memset(p, 1, bytes);
  asm volatile("" : : "r"(p) : "memory");  // the block is used: no elision
  const std::size_t mapped = mallinfo2().hblkhd;
  std::free(p);
  return mapped;
}

// 600 MiB: more than the image memory's rollout tensors at L = 40 (514 MiB),
// above the 256 MiB that had made every such tensor a fresh mapping.
constexpr std::size_t kBlock = std::size_t(600) << 20;

TEST(KeepFreedMemory, ABlockOf600MiBComesFromTheHeapAndIsReusedWithoutFaults) {
  if (kOwnAllocator) GTEST_SKIP() << "a sanitizer's allocator, not glibc's";
  datnav::keep_freed_memory();
  EXPECT_LT(touch_block(kBlock), kBlock) << "the block was mapped on its own (mmap)";
  // Freed, it stays in the heap: touching it again costs (almost) no page
  // faults, where a mapping would fault in all 153,600 of its 4 KiB pages.
  const long before = minor_faults();
  touch_block(kBlock);
  EXPECT_LT(minor_faults() - before, 1000);
}

TEST(KeepFreedMemory, The256MiBThresholdItHadMapsSuchABlock) {
  // The control, in a child process so that it leaves this one's settings
  // alone: with the threshold keep_freed_memory() used to set, the same
  // block is a mapping of its own (the first test would fail).
  if (kOwnAllocator) GTEST_SKIP() << "a sanitizer's allocator, not glibc's";
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    malloc_trim(0);  // no free heap top left from another test to serve it
    _exit(touch_block(kBlock) >= kBlock ? 0 : 1);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "a 256 MiB threshold did not map a 600 MiB block";
}

}  // namespace
