#include "swarmtrack/thread_pool.hpp"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <limits>
#include <map>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace swarmtrack {
namespace {

// How long an idle thread spins before it sleeps. The search's serial steps between two batches take
// a few microseconds, a condition-variable wake-up tens of microseconds (more on a loaded machine);
// spinning longer than this only burns a core another process may want.
constexpr auto kSpin = std::chrono::microseconds(100);

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#else
  std::this_thread::yield();
#endif
}

// Spins until done() or the spin time is over; returns done().
template <typename Done>
bool spin_until(Done done) {
  const auto deadline = std::chrono::steady_clock::now() + kSpin;
  for (;;) {
    for (int i = 0; i < 64; ++i) {
      if (done()) return true;
      cpu_relax();
    }
    if (std::chrono::steady_clock::now() > deadline) return done();
  }
}

// `next` of a batch whose generation is announced but whose job is still being set up.
constexpr std::uint32_t kClosed = std::numeric_limits<std::uint32_t>::max();

constexpr std::uint64_t pack(std::uint32_t generation, std::uint32_t next) {
  return (std::uint64_t{generation} << 32) | next;
}
constexpr std::uint32_t generation_of(std::uint64_t t) { return static_cast<std::uint32_t>(t >> 32); }
constexpr std::uint32_t next_of(std::uint64_t t) { return static_cast<std::uint32_t>(t); }

// A share's word: generation, then the share's unclaimed items [front, back).
constexpr std::uint64_t pack_share(std::uint32_t generation, std::size_t front, std::size_t back) {
  return (std::uint64_t{generation} << 32) | (std::uint64_t{front} << 16) | back;
}
constexpr std::size_t front_of(std::uint64_t s) { return (s >> 16) & 0xFFFF; }
constexpr std::size_t back_of(std::uint64_t s) { return s & 0xFFFF; }

}  // namespace

int ThreadPool::hardware_threads() {
  unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

int ThreadPool::default_threads() {
  // Read once: pools of "all threads" made before and after a change would differ.
  static const int n = [] {
    const char* v = std::getenv("SWARMTRACK_THREADS");
    const int t = v ? std::atoi(v) : 0;
    return t > 0 ? t : hardware_threads();
  }();
  return n;
}

std::shared_ptr<ThreadPool> ThreadPool::shared(int threads) {
  static std::mutex mutex;
  static std::map<int, std::shared_ptr<ThreadPool>> pools;
  if (threads <= 0) threads = default_threads();
  std::lock_guard<std::mutex> lock(mutex);
  auto& pool = pools[threads];
  if (!pool) pool = std::make_shared<ThreadPool>(threads);
  return pool;
}

ThreadPool::ThreadPool(int threads) : shares_(threads <= 0 ? default_threads() : threads) {
  if (threads <= 0) threads = default_threads();
  team_.size_ = threads;
  for (int w = 1; w < threads; ++w) workers_.emplace_back([this, w] { worker_loop(w); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_.store(true);
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

Shares::Shares(int threads) : share_(std::make_unique<Share[]>(static_cast<std::size_t>(threads))), threads_(threads) {}

void Shares::open(int w, std::uint32_t generation, std::size_t n, std::size_t from) {
  const std::size_t T = static_cast<std::size_t>(threads_), k = static_cast<std::size_t>(w), end = (k + 1) * n / T;
  share_[k].word.store(pack_share(generation, std::min(end, std::max(from, k * n / T)), end), std::memory_order_release);
}

bool Shares::claim(std::uint32_t generation, int worker, std::size_t block, bool steal, std::size_t& begin,
                   std::size_t& end) {
  const std::size_t T = static_cast<std::size_t>(threads_);
  for (std::size_t k = 0; k < (steal ? T : 1); ++k) {
    const bool own = k == 0;
    std::atomic<std::uint64_t>& word = share_[(static_cast<std::size_t>(worker) + k) % T].word;
    std::uint64_t s = word.load(std::memory_order_acquire);
    for (;;) {
      if (generation_of(s) != generation) return false;  // another round: this one is finished
      const std::size_t front = front_of(s), back = back_of(s);
      if (front >= back) break;
      // The owner takes whole blocks while two are left, then (with others to share the end) halves the
      // rest, down to one item, so that the threads finish together; a thief takes half of what is
      // left, at most a block.
      const std::size_t left = back - front, half = (left + 1) / 2;
      const std::size_t len = !own ? std::min(block, half)
                              : T == 1 || left >= 2 * block ? std::min(block, left)
                                                            : std::min(left, half);
      const std::uint64_t claimed = own ? pack_share(generation, front + len, back) : pack_share(generation, front, back - len);
      if (word.compare_exchange_weak(s, claimed, std::memory_order_acq_rel, std::memory_order_acquire)) {
        begin = own ? front : back - len;
        end = begin + len;
        return true;
      }
    }
  }
  return false;
}

bool ThreadPool::Team::arrive(std::uint32_t& phase) {
  phase = phase_.load(std::memory_order_acquire);
  if (arrived_.fetch_add(1, std::memory_order_acq_rel) + 1 < size_) return false;
  arrived_.store(0, std::memory_order_relaxed);  // before the release below: the next round counts from 0
  phase_.store(phase + 1, std::memory_order_release);
  return true;
}

void ThreadPool::Team::wait(std::uint32_t phase) {
  auto over = [&] { return phase_.load(std::memory_order_acquire) != phase || cancelled_.load(std::memory_order_relaxed); };
  if (!spin_until(over))
    while (!over()) std::this_thread::yield();  // a thread of the team is not running: let it
  if (phase_.load(std::memory_order_acquire) == phase) throw Cancelled{};
}

void ThreadPool::run_chunks(std::uint32_t generation, int worker) {
  const std::size_t threads = static_cast<std::size_t>(size());
  std::uint64_t t = ticket_.load(std::memory_order_acquire);
  for (;;) {
    if (generation_of(t) != generation) return;  // a newer batch: this one is finished
    if (next_of(t) == kClosed) {  // announced, being set up: wait for it to open
      cpu_relax();
      t = ticket_.load(std::memory_order_acquire);
      continue;
    }
    // n_ may already describe the next batch (the caller closes this one first, then sets n_ with
    // release, read here with acquire): then the claim below fails, as the ticket has moved on. So
    // may team_batch_: then no share's word carries this generation.
    const std::size_t n = n_.load(std::memory_order_acquire), min_chunk = min_chunk_.load(std::memory_order_relaxed);
    if (team_batch_.load(std::memory_order_relaxed)) {  // each thread its own index
      std::size_t begin, end;
      while (shares_.claim(generation, worker, 1, false, begin, end)) run_chunk(begin, end, n, worker);
      return;
    }
    const std::size_t begin = next_of(t);
    if (begin >= n) return;
    const std::size_t left = n - begin;
    const std::size_t len = std::min(left, std::max(min_chunk, (left + 2 * threads - 1) / (2 * threads)));
    if (!ticket_.compare_exchange_weak(t, pack(generation, static_cast<std::uint32_t>(begin + len)),
                                       std::memory_order_acq_rel, std::memory_order_acquire))
      continue;  // t now holds the current ticket
    run_chunk(begin, begin + len, n, worker);
    t = ticket_.load(std::memory_order_acquire);
  }
}

void ThreadPool::run_chunk(std::size_t begin, std::size_t end, std::size_t n, int worker) {
  try {
    (*job_.load(std::memory_order_relaxed))(begin, end, worker);
  } catch (...) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!error_) error_ = std::current_exception();
    failed_.store(true, std::memory_order_relaxed);
  }
  // Whoever finishes the last item wakes the caller if it went to sleep. The caller says so before it
  // checks the count for the last time (both sequentially consistent): either it sees the count, or
  // this thread sees it sleeping and notifies under the mutex, which the caller holds until it waits.
  if (completed_.fetch_add(end - begin) + (end - begin) == n && caller_sleeping_.load()) {
    std::lock_guard<std::mutex> lock(mutex_);
    done_.notify_all();
  }
}

void ThreadPool::worker_loop(int worker) {
  std::uint32_t seen = 0;
  for (;;) {
    auto fresh = [&] { return stop_.load(std::memory_order_relaxed) || generation_of(ticket_.load()) != seen; };
    if (!spin_until(fresh)) {
      std::unique_lock<std::mutex> lock(mutex_);
      // Counted before the re-check (both sequentially consistent): either this worker sees the new
      // batch here, or the caller sees it sleeping and notifies under the mutex.
      sleeping_workers_.fetch_add(1);
      wake_.wait(lock, fresh);
      sleeping_workers_.fetch_sub(1);
    }
    if (stop_.load()) return;
    seen = generation_of(ticket_.load(std::memory_order_acquire));
    run_chunks(seen, worker);
  }
}

void ThreadPool::run(std::size_t n, const ChunkFn& fn, std::size_t min_chunk) {
  if (n == 0) return;
  min_chunk = std::max<std::size_t>(min_chunk, 1);
  if (size() == 1 || n <= min_chunk) {
    fn(0, n, 0);
    return;
  }
  constexpr std::size_t kMaxBatch = kClosed - 1;
  if (n > kMaxBatch) {  // indices are 32-bit in the ticket: run huge ranges as several batches
    for (std::size_t offset = 0; offset < n; offset += kMaxBatch) {
      const std::size_t m = std::min(kMaxBatch, n - offset);
      run(m, [&](std::size_t b, std::size_t e, int w) { fn(offset + b, offset + e, w); }, min_chunk);
    }
    return;
  }
  run_batch(n, fn, min_chunk, false);
}

void ThreadPool::run_team(const TeamFn& fn) {
  if (size() == 1) {
    Team alone;  // its sync() returns at once
    return fn(alone, 0);
  }
  run_batch(static_cast<std::size_t>(size()), [&](std::size_t, std::size_t, int worker) {
    try {
      fn(team_, worker);
    } catch (const Team::Cancelled&) {  // another thread failed: its exception is the one to report
    } catch (...) {
      team_.cancelled_.store(true);
      throw;
    }
  }, 1, true);
}

void ThreadPool::run_batch(std::size_t n, const ChunkFn& fn, std::size_t min_chunk, bool team) {
  std::lock_guard<std::mutex> batch(run_mutex_);
  // Close the finished batch before changing its description: a worker still holding that batch's
  // last ticket could otherwise claim items of the next batch's n_ under the old generation.
  const std::uint32_t generation = generation_of(ticket_.load(std::memory_order_relaxed)) + 1;
  ticket_.store(pack(generation, kClosed));
  job_.store(&fn, std::memory_order_relaxed);
  min_chunk_.store(min_chunk, std::memory_order_relaxed);
  team_batch_.store(team, std::memory_order_relaxed);
  completed_.store(0, std::memory_order_relaxed);
  failed_.store(false, std::memory_order_relaxed);
  if (team) {  // under run_mutex_, as team_ is the pool's: one team at a time
    team_.arrived_.store(0, std::memory_order_relaxed);
    team_.cancelled_.store(false, std::memory_order_relaxed);
    for (int w = 0; w < size(); ++w) shares_.open(w, generation, n);
  }
  n_.store(n, std::memory_order_release);
  ticket_.store(pack(generation, 0));  // opens and publishes the job (sequentially consistent, see worker_loop)
  if (sleeping_workers_.load() > 0) {
    std::lock_guard<std::mutex> lock(mutex_);
    wake_.notify_all();
  }
  run_chunks(generation, 0);
  auto finished = [&] { return completed_.load(std::memory_order_acquire) == n; };
  if (!spin_until(finished)) {
    std::unique_lock<std::mutex> lock(mutex_);
    caller_sleeping_.store(true);
    done_.wait(lock, [&] { return completed_.load() == n; });
    caller_sleeping_.store(false);
  }
  if (failed_.load(std::memory_order_acquire)) {  // the batch is over: no chunk sets it any more
    std::exception_ptr error;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      std::swap(error, error_);
    }
    std::rethrow_exception(error);
  }
}

}  // namespace swarmtrack
