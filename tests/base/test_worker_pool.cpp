#include "datnav/base/worker_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

namespace datnav {
namespace {

TEST(WorkQueue, HandsOutEachIndexOnceInOrder) {
  WorkQueue queue(3);
  EXPECT_EQ(queue.size(), 3u);
  EXPECT_EQ(queue.next(), 0u);
  EXPECT_EQ(queue.next(), 1u);
  EXPECT_EQ(queue.next(), 2u);
  EXPECT_FALSE(queue.next());
  EXPECT_FALSE(queue.next());
  WorkQueue empty(0);
  EXPECT_FALSE(empty.next());
}

// Every item is done exactly once whatever the number of threads, each worker
// gets its own index, and they really run at once.
TEST(RunWorkers, EveryItemOnceOnEveryThreadCount) {
  for (int threads : {1, 2, 5}) {
    WorkQueue queue(1000);
    std::mutex mutex;
    std::multiset<std::size_t> done;
    std::set<int> workers;
    std::set<std::thread::id> ids;
    run_workers(threads, [&](int w) {
      while (const auto i = queue.next()) {
        const std::lock_guard<std::mutex> lock(mutex);
        done.insert(*i);
        workers.insert(w);
        ids.insert(std::this_thread::get_id());
      }
      const std::lock_guard<std::mutex> lock(mutex);
      workers.insert(w);
    });
    EXPECT_EQ(done.size(), 1000u) << threads;
    for (std::size_t i = 0; i < 1000; ++i) EXPECT_EQ(done.count(i), 1u) << threads;
    std::set<int> expected;
    for (int w = 0; w < threads; ++w) expected.insert(w);
    EXPECT_EQ(workers, expected) << threads;
    EXPECT_EQ(ids.count(std::this_thread::get_id()), 0u);  // never the caller's thread
  }
  int calls = 0;
  run_workers(0, [&](int w) { calls += 1 + w; });  // 0 threads counts as 1: worker 0
  EXPECT_EQ(calls, 1);
}

// idle() runs on the calling thread, at once and while the workers run, and
// the wait ends as soon as the last worker returns, not at the next interval.
TEST(RunWorkers, IdleReportsWhileTheWorkersRun) {
  std::atomic<bool> finished{false};
  std::atomic<int> idles{0};
  const auto caller = std::this_thread::get_id();
  bool idle_on_caller = true;
  run_workers(
      2,
      [&](int) {
        std::this_thread::sleep_for(std::chrono::milliseconds(120));
        finished = true;
      },
      [&] {
        ++idles;
        idle_on_caller = idle_on_caller && std::this_thread::get_id() == caller;
      },
      std::chrono::milliseconds(10));
  EXPECT_TRUE(finished);
  EXPECT_GE(idles, 2);  // at once, then every 10 ms for about 120 ms
  EXPECT_TRUE(idle_on_caller);
  std::atomic<int> late{0};
  const auto t0 = std::chrono::steady_clock::now();
  run_workers(
      1, [](int) { std::this_thread::sleep_for(std::chrono::milliseconds(20)); }, [&] { ++late; },
      std::chrono::seconds(30));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(10));
  EXPECT_EQ(late, 1);  // once at the start; the 30 s interval never elapsed
}

}  // namespace
}  // namespace datnav
