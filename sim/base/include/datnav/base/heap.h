// The C allocator's settings for every datnav process.
#pragma once

namespace datnav {

// glibc returns freed blocks above its (dynamic) mmap and trim thresholds to
// the kernel and faults them back in on the next allocation. llvmpipe's
// per-draw buffers then cost page faults every frame (177k faults and 2-3x
// slower frames in a bare GL loop over a 36k-triangle house; issue 13) and
// LibTorch's per-step tensors a third of the DAT learner's time (bench_dat).
// This keeps freed memory in the heap: allocations up to 256 MiB come from
// the heap, not from mmap, and the heap's top is given back only above 1 GiB
// free. Call it once at start-up, before the first thread starts (the CLI's
// main, the Python module's import, the benchmarks).
void keep_freed_memory();

}  // namespace datnav
