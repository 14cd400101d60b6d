#include "datnav/base/worker_pool.h"

#include <algorithm>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

namespace datnav {

void run_workers(int threads, const std::function<void(int worker)>& worker,
                 const std::function<void()>& idle, std::chrono::milliseconds interval) {
  threads = std::max(threads, 1);
  std::mutex mutex;
  std::condition_variable returned;
  int running = threads;
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads));
  for (int w = 0; w < threads; ++w) {
    pool.emplace_back([&, w] {
      worker(w);
      {
        const std::lock_guard<std::mutex> lock(mutex);
        --running;
      }
      returned.notify_all();
    });
  }
  {
    std::unique_lock<std::mutex> lock(mutex);
    while (running > 0) {
      if (idle) {
        lock.unlock();
        idle();
        lock.lock();
        if (running == 0) break;
      }
      returned.wait_for(lock, interval, [&] { return running == 0; });
    }
  }
  for (auto& t : pool) t.join();
}

}  // namespace datnav
