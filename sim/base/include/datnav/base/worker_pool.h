// The one way datnav runs work in parallel (eval's episodes, the state cache's
// scenes, the library's rooms): N threads each running the same worker
// function, which takes items from a WorkQueue, while the calling thread waits
// and, when asked, reports progress.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <optional>

namespace datnav {

// Hands out the indices 0 .. count - 1, each once, in increasing order, to any
// number of threads.
class WorkQueue {
 public:
  explicit WorkQueue(std::size_t count) : count_(count) {}
  std::optional<std::size_t> next() {
    const std::size_t i = next_.fetch_add(1);
    if (i >= count_) return std::nullopt;
    return i;
  }
  std::size_t size() const { return count_; }

 private:
  std::atomic<std::size_t> next_{0};
  std::size_t count_;
};

// Runs worker(w) for w = 0 .. threads - 1, each on a thread of its own, and
// returns when every one has returned (threads < 1 counts as 1). Meanwhile the
// calling thread calls idle() at once and then every `interval` until the last
// worker returns; it wakes as soon as that happens and does not call idle()
// after it. Without idle it only waits. The worker must not throw.
void run_workers(int threads, const std::function<void(int worker)>& worker,
                 const std::function<void()>& idle = {},
                 std::chrono::milliseconds interval = std::chrono::milliseconds(200));

}  // namespace datnav
