#include "datnav/base/heap.h"

#include <malloc.h>

namespace datnav {

void keep_freed_memory() {
  // Setting either threshold also turns off glibc's dynamic adjustment of both.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

}  // namespace datnav
