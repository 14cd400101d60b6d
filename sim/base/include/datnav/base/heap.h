// The C allocator's settings for every datnav process.
#pragma once

namespace datnav {

// glibc returns freed blocks above its (dynamic) mmap and trim thresholds to
// the kernel and faults them back in on the next allocation. llvmpipe's
// per-draw buffers then cost page faults every frame (177k faults and 2-3x
// slower frames in a bare GL loop over a 36k-triangle house; issue 13) and
// LibTorch's per-step tensors a third of the DAT learner's time (bench_dat);
// a PPO update of the image memory at L = 27, whose rollout tensors pass
// 256 MiB, took 1.48 s with a 256 MiB threshold against 0.67 s with 1 GiB.
// This keeps freed memory in the heap: allocations up to 1 GiB come from the
// heap, not from mmap, and the heap's top is given back only above 2 GiB free
// (blocks of threads other than the main one above glibc's 64 MiB arena heaps
// are still mapped). Call it once at start-up, before the first thread starts
// (the CLI's main, the Python module's import, the benchmarks).
void keep_freed_memory();

}  // namespace datnav
