#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <stdexcept>
#include <vector>

#include "swarmtrack/thread_pool.hpp"

using swarmtrack::ThreadPool;

TEST(ThreadPool, EveryIndexExactlyOnce) {
  for (int threads : {1, 2, 3}) {
    ThreadPool pool(threads);
    for (std::size_t n : {0u, 1u, 7u, 1000u, 12345u}) {
      std::vector<std::atomic<int>> hits(n);
      pool.run(n, [&](std::size_t b, std::size_t e, int worker) {
        ASSERT_GE(worker, 0);
        ASSERT_LT(worker, pool.size());
        for (std::size_t i = b; i < e; ++i) hits[i]++;
      });
      for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(hits[i].load(), 1) << "index " << i << " n " << n;
    }
  }
}

TEST(ThreadPool, WorkerExceptionReachesCaller) {
  ThreadPool pool(2);
  EXPECT_THROW(pool.run(1000, [](std::size_t b, std::size_t, int) {
    if (b > 0) throw std::runtime_error("boom");
  }), std::runtime_error);
  // The pool still works after a failed batch.
  std::atomic<int> count{0};
  pool.run(100, [&](std::size_t b, std::size_t e, int) { count += static_cast<int>(e - b); });
  EXPECT_EQ(count.load(), 100);
}

TEST(ThreadPool, ManyBatchesInARow) {
  ThreadPool pool(2);
  long total = 0;
  for (int r = 0; r < 2000; ++r) {
    std::atomic<long> sum{0};
    pool.run(64, [&](std::size_t b, std::size_t e, int) {
      for (std::size_t i = b; i < e; ++i) sum += static_cast<long>(i);
    });
    total += sum.load();
  }
  EXPECT_EQ(total, 2000L * (63 * 64 / 2));
}

TEST(ThreadPool, SharedPoolsArePerThreadCount) {
  const auto two = ThreadPool::shared(2), one = ThreadPool::shared(1);
  EXPECT_EQ(two, ThreadPool::shared(2));
  EXPECT_NE(two, one);
  EXPECT_EQ(two->size(), 2);
  EXPECT_EQ(one->size(), 1);
  EXPECT_EQ(ThreadPool::shared(0), ThreadPool::shared(ThreadPool::hardware_threads()));
}

TEST(ThreadPool, SharesRunEveryIndexOnceInBlocksWithinOneShare) {
  for (int threads : {1, 2, 3}) {
    ThreadPool pool(threads);
    for (std::size_t n : {0u, 1u, 2u, 7u, 50u, 51u, 1000u, 65535u, 70000u})
      for (std::size_t block : {1u, 8u, 16u}) {
        std::vector<std::atomic<int>> hits(n);
        std::atomic<int> too_long{0}, across{0};
        pool.run_shares(n, [&](std::size_t b, std::size_t e, int worker) {
          ASSERT_LT(worker, pool.size());
          if (e - b > block) too_long++;
          // Below 65536 items (a batch's most) each chunk lies in one thread's share [w n / T, (w + 1) n / T).
          const std::size_t T = static_cast<std::size_t>(pool.size());
          std::size_t w = 0;
          while ((w + 1) * n / T <= b) ++w;
          if (n < 65536 && e > (w + 1) * n / T) across++;
          for (std::size_t i = b; i < e; ++i) hits[i]++;
        }, block);
        for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(hits[i].load(), 1) << threads << " " << n << " " << block;
        EXPECT_EQ(too_long.load(), 0) << threads << " " << n << " " << block;
        EXPECT_EQ(across.load(), 0) << threads << " " << n << " " << block;
      }
  }
}

TEST(ThreadPool, SharesOfASlowThreadAreTakenByTheOthers) {
  // The caller holds its first block for a while: the worker must finish its own share and take the
  // caller's remaining items from the back, so the batch ends with the caller's first block.
  ThreadPool pool(2);
  for (int r = 0; r < 5; ++r) {
    std::atomic<int> worker_items{0}, caller_items{0};
    pool.run_shares(64, [&](std::size_t b, std::size_t e, int w) {
      if (w == 0 && b == 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
      (w == 0 ? caller_items : worker_items) += static_cast<int>(e - b);
    }, 8);
    EXPECT_EQ(worker_items.load() + caller_items.load(), 64);
    EXPECT_GT(worker_items.load(), 32) << "round " << r;  // its share and some of the caller's
  }
}
