// A persistent pool of worker threads for batch work.
//
// `run(n, fn)` splits [0, n) into contiguous chunks and calls fn(begin, end, worker) on the workers and
// the calling thread; it returns when all chunks are done. Each index is processed exactly once and
// nothing depends on which worker did it, so results are identical for any thread count. An exception
// thrown by a chunk is re-raised on the calling thread after the batch has finished.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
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
  // min_chunk: below this many items per thread the work is not split (thread start-up dominates).
  void run(std::size_t n, const ChunkFn& fn, std::size_t min_chunk = 1);

  static int hardware_threads();

 private:
  void worker_loop(int worker);
  void run_chunks(int worker);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  const ChunkFn* job_ = nullptr;
  std::size_t n_ = 0, chunk_ = 0, next_chunk_ = 0, n_chunks_ = 0, finished_chunks_ = 0;
  unsigned long generation_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
  std::mutex run_mutex_;  // one batch at a time per pool
};

}  // namespace swarmtrack
