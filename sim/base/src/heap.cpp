#include "datnav/base/heap.h"

#include <malloc.h>

#include <climits>
#include <initializer_list>

namespace datnav {

void keep_freed_memory() {
  // Setting either threshold also turns off glibc's dynamic adjustment of both.
  // 1 GiB where glibc takes it; a glibc that refuses so large a threshold gets
  // the largest of the smaller ones it takes.
  for (const int mmap_threshold : {1 << 30, 256 << 20, 32 << 20}) {
    if (mallopt(M_MMAP_THRESHOLD, mmap_threshold) == 1) break;
  }
  mallopt(M_TRIM_THRESHOLD, INT_MAX);
}

}  // namespace datnav
