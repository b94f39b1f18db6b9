#include <gtest/gtest.h>

#include <atomic>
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
