// A persistent pool of worker threads for batch work.
//
// `run(n, fn)` splits [0, n) into contiguous chunks and calls fn(begin, end, worker) on the workers and
// the calling thread; it returns when all chunks are done. Each index is processed exactly once and
// nothing depends on which worker did it, so results are identical for any thread count. An exception
// thrown by a chunk is re-raised on the calling thread after the batch has finished.
//
// The trackers call run() tens of times per frame on batches of ~50 particles, so a batch must start
// and finish in microseconds: chunks are claimed with one atomic compare-and-swap (no mutex), idle
// workers spin briefly (with a pause instruction) before they sleep on a condition variable, and the
// caller likewise spins briefly for the last chunks. Chunks are "guided": each claim takes a share of
// what is left, so a batch starts with big chunks (few claims) and ends with small ones (the threads
// finish together). run_shares() instead gives each thread its own share of the batch, for batches
// whose items keep their data from one batch to the next.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace swarmtrack {

class ThreadPool {
 public:
  using ChunkFn = std::function<void(std::size_t begin, std::size_t end, int worker)>;

  // threads <= 0 means all hardware threads.
  explicit ThreadPool(int threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }  // workers plus the caller
  // min_chunk: no chunk is smaller than this (except the last), and a batch of at most min_chunk items
  // runs on the calling thread alone (waking a worker would cost more than it saves).
  void run(std::size_t n, const ChunkFn& fn, std::size_t min_chunk = 1);
  // Like run(), but thread w (0 = the caller) owns the w-th contiguous share of [0, n) and runs it
  // front to back in chunks of at most `block` items (smaller as the share runs out); a thread done
  // with its share takes chunks from the back of the others'. Batch after batch the same items then
  // run on the same core, where their data stays cached, and most chunks are whole vector blocks.
  // Shares index 16-bit items: a batch of 65536 or more runs as several batches.
  void run_shares(std::size_t n, const ChunkFn& fn, std::size_t block);

  static int hardware_threads();
  // The process's pool of this many threads (<= 0: all), created on first use. A tracking loop's
  // feature extraction, likelihood and search all take turns on it: with a pool each, the idle one's
  // spinning threads would compete for the cores with the busy one's. Never call run() from inside a
  // chunk of the same pool (the batch would wait for itself).
  static std::shared_ptr<ThreadPool> shared(int threads);

 private:
  void worker_loop(int worker);
  // Claims and runs chunks of batch `generation` until none is left (or a newer batch has started).
  void run_chunks(std::uint32_t generation, int worker);
  // run_shares' claims: from the front of worker's own share, else from the back of another's. False
  // when no share of batch `generation` has items left.
  // Runs items [begin, end) of the n in batch, records an exception, counts them done.
  void run_chunk(std::size_t begin, std::size_t end, std::size_t n, int worker);
  bool claim_share(std::uint32_t generation, int worker, std::size_t& begin, std::size_t& end);
  // The batch's set-up, shared by run() and run_shares(): publishes fn for n items and joins in.
  void run_batch(std::size_t n, const ChunkFn& fn, std::size_t min_chunk, bool shares);

  std::vector<std::thread> workers_;
  // The batch: generation (high 32 bits) and the next unclaimed index (low 32 bits) in one word, so a
  // worker that wakes late for an old batch cannot claim work of a newer one. Publishing a new
  // generation (release) makes the job fields below visible to the workers that see it (acquire).
  std::atomic<std::uint64_t> ticket_{0};
  std::atomic<const ChunkFn*> job_{nullptr};
  std::atomic<std::size_t> n_{0}, min_chunk_{1};
  std::atomic<bool> shares_{false};  // the batch is run_shares'
  // Per thread, its share: generation (high 32 bits), front and back (16 bits each), claimed by
  // compare-and-swap like the ticket; each on its own cache line, as owner and thief both write it.
  struct alignas(64) Share {
    std::atomic<std::uint64_t> word{0};
  };
  std::unique_ptr<Share[]> share_;
  // Items of the current batch finished: the caller waits on this line, so it is not the claims' line.
  alignas(64) std::atomic<std::size_t> completed_{0};
  // Sleeping: workers wait on wake_ once their spin is over; the caller on done_. The fast path takes
  // no lock (a cache-line transfer between cores costs about 150 ns here): the mutex only guards the
  // sleeps and error_, and failed_ says whether error_ needs reading.
  alignas(64) std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::atomic<int> sleeping_workers_{0};
  std::atomic<bool> caller_sleeping_{false};
  std::atomic<bool> stop_{false}, failed_{false};
  std::exception_ptr error_;  // guarded by mutex_
  std::mutex run_mutex_;      // one batch at a time per pool
};

}  // namespace swarmtrack
