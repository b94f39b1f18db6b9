#include "swarmtrack/thread_pool.hpp"

#include <algorithm>

namespace swarmtrack {

int ThreadPool::hardware_threads() {
  unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

ThreadPool::ThreadPool(int threads) {
  if (threads <= 0) threads = hardware_threads();
  for (int w = 1; w < threads; ++w) workers_.emplace_back([this, w] { worker_loop(w); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

void ThreadPool::run_chunks(int worker) {
  for (;;) {
    std::size_t c;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (next_chunk_ >= n_chunks_) return;
      c = next_chunk_++;
    }
    const std::size_t begin = c * chunk_, end = std::min(n_, begin + chunk_);
    try {
      (*job_)(begin, end, worker);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!error_) error_ = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (++finished_chunks_ == n_chunks_) done_.notify_all();
    }
  }
}

void ThreadPool::worker_loop(int worker) {
  unsigned long seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
    }
    run_chunks(worker);
  }
}

void ThreadPool::run(std::size_t n, const ChunkFn& fn, std::size_t min_chunk) {
  if (n == 0) return;
  const std::size_t threads = static_cast<std::size_t>(size());
  if (threads == 1 || n <= std::max<std::size_t>(min_chunk, 1)) {
    fn(0, n, 0);
    return;
  }
  std::lock_guard<std::mutex> batch(run_mutex_);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job_ = &fn;
    n_ = n;
    // A few chunks per thread balance uneven work without much locking.
    chunk_ = std::max<std::size_t>(std::max<std::size_t>(min_chunk, 1), (n + 4 * threads - 1) / (4 * threads));
    n_chunks_ = (n + chunk_ - 1) / chunk_;
    next_chunk_ = 0;
    finished_chunks_ = 0;
    error_ = nullptr;
    ++generation_;
  }
  wake_.notify_all();
  run_chunks(0);
  std::exception_ptr error;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return finished_chunks_ == n_chunks_; });
    job_ = nullptr;
    error = error_;
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace swarmtrack
