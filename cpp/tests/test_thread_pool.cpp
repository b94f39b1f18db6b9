#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <stdexcept>
#include <vector>

#include "swarmtrack/thread_pool.hpp"

using swarmtrack::Shares;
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

TEST(Shares, EveryIndexOnceInChunksWithinOneShareOwnersFromTheFront) {
  for (int threads : {1, 2, 3})
    for (std::size_t n : {1u, 2u, 7u, 50u, 51u, 1000u, 65535u})
      for (std::size_t block : {1u, 8u, 16u}) {
        Shares shares(threads);
        for (int w = 0; w < threads; ++w) shares.open(w, 7, n);
        std::vector<std::atomic<int>> hits(n);
        std::atomic<int> too_long{0}, across{0}, owner_out_of_order{0};
        auto share_of = [&](std::size_t i) {
          std::size_t w = 0;
          while ((w + 1) * n / threads <= i) ++w;
          return w;
        };
        std::vector<std::thread> team;
        for (int w = 0; w < threads; ++w)
          team.emplace_back([&, w] {
            std::size_t b, e, next = w * n / threads;
            while (shares.claim(7, w, block, true, b, e)) {
              if (e - b > block) too_long++;
              if (e - 1 < b || share_of(e - 1) != share_of(b)) across++;
              if (share_of(b) == static_cast<std::size_t>(w)) {
                if (b != next) owner_out_of_order++;
                next = e;
              }
              for (std::size_t i = b; i < e; ++i) hits[i]++;
            }
          });
        for (auto& t : team) t.join();
        for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(hits[i].load(), 1) << threads << " " << n << " " << block;
        EXPECT_EQ(too_long.load(), 0) << threads << " " << n << " " << block;
        EXPECT_EQ(across.load(), 0) << threads << " " << n << " " << block;
        EXPECT_EQ(owner_out_of_order.load(), 0) << threads << " " << n << " " << block;
      }
}

TEST(Shares, ThievesTakeAnIdleThreadsShareFromTheBackAndOtherRoundsNothing) {
  Shares shares(3);
  for (int w = 0; w < 3; ++w) shares.open(w, 1, 90);
  std::size_t b, e;
  EXPECT_FALSE(shares.claim(2, 0, 8, true, b, e));  // another round
  // Thread 2 never comes: threads 0 and 1 run their shares and then all of 2's, from its back.
  std::vector<int> hits(90, 0);
  std::size_t last_stolen_end = 90;
  int stolen = 0;
  for (int w : {0, 1})
    while (shares.claim(1, w, 8, true, b, e)) {
      for (std::size_t i = b; i < e; ++i) hits[i]++;
      if (b >= 60) {
        EXPECT_EQ(e, last_stolen_end);  // each theft the back of what is left
        last_stolen_end = b, stolen += static_cast<int>(e - b);
      }
    }
  for (int i = 0; i < 90; ++i) EXPECT_EQ(hits[i], 1) << i;
  EXPECT_EQ(stolen, 30);
  EXPECT_FALSE(shares.claim(1, 2, 8, true, b, e));
  EXPECT_FALSE(shares.claim(1, 2, 8, false, b, e));
}

TEST(Shares, OpenedFromAnItemTheItemsBeforeItAreNeverHandedOut) {
  // Each thread keeps the front of its share (the search scores those itself) and opens the rest: the
  // claims hand out exactly the opened items, once each, also when `from` lies outside the share.
  for (std::size_t from : {0u, 9u, 30u, 45u, 200u}) {
    Shares shares(2);
    const std::size_t n = 60;
    shares.open(0, 3, n, from);                  // share [0, 30)
    shares.open(1, 3, n, from < 30 ? 30 + from : from);  // share [30, 60)
    std::vector<int> hits(n, 0);
    std::size_t b, e;
    for (int w : {1, 0, 1})
      while (shares.claim(3, w, 8, true, b, e))
        for (std::size_t i = b; i < e; ++i) hits[i]++;
    for (std::size_t i = 0; i < n; ++i) {
      const bool opened = i < 30 ? i >= from : i >= (from < 30 ? 30 + from : from);
      EXPECT_EQ(hits[i], opened ? 1 : 0) << "from " << from << " item " << i;
    }
  }
}

TEST(ThreadPool, TeamRunsEveryThreadAtOnceAndSyncOrdersTheRounds) {
  for (int threads : {1, 2, 3}) {
    ThreadPool pool(threads);
    for (int repeat = 0; repeat < 3; ++repeat) {
      std::vector<long> slot(static_cast<std::size_t>(threads), -1);
      std::atomic<int> wrong{0}, ran{0};
      pool.run_team([&](ThreadPool::Team& team, int w) {
        EXPECT_EQ(team.size(), threads);
        ran++;
        for (long round = 0; round < 300; ++round) {
          slot[static_cast<std::size_t>(w)] = round * 10 + w;  // plain writes, ordered by sync
          team.sync();
          for (int k = 0; k < threads; ++k)
            if (slot[static_cast<std::size_t>(k)] != round * 10 + k) wrong++;
          team.sync();
        }
      });
      EXPECT_EQ(ran.load(), threads);
      EXPECT_EQ(wrong.load(), 0);
    }
  }
}

TEST(ThreadPool, TeamExceptionReachesTheCallerWithoutHangingTheOthers) {
  ThreadPool pool(3);
  for (int thrower : {0, 1, 2}) {
    EXPECT_THROW(pool.run_team([&](ThreadPool::Team& team, int w) {
      team.sync();
      if (w == thrower) throw std::runtime_error("boom");
      for (int r = 0; r < 10; ++r) team.sync();  // the others wait here for the thrower
    }), std::runtime_error);
  }
  std::atomic<int> ran{0};  // the pool and its team still work
  pool.run_team([&](ThreadPool::Team& team, int) {
    team.sync();
    ran++;
  });
  EXPECT_EQ(ran.load(), 3);
}
