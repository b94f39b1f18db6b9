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
// finish together). run_team() instead runs one function on every thread at once, for loops of short
// rounds that meet at barriers.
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

// Contiguous shares of [0, n), one per thread: thread w's is [w n / T, (w + 1) n / T). Its owner claims
// it front to back, in blocks and then in halves of what is left; a thread done with its own takes
// from the back of the others' (half of what is left, at most a block), away from the owner's next
// chunk. So from round to round the same items go to the same thread, whose cache holds their data.
// A share is one word (generation, front, back: 32 + 16 + 16 bits) claimed by compare-and-swap, on its
// own cache line; a claim for another generation fails, so a thread late for one round cannot take
// items of the next.
class Shares {
 public:
  static constexpr std::size_t kMaxItems = 0xFFFF;
  explicit Shares(int threads);
  // Opens round `generation` of thread w's share of [0, n), n <= kMaxItems, from item `from` on (the
  // items before it are its owner's alone), with release: a thread that learns of the round through an
  // acquire sees it.
  void open(int w, std::uint32_t generation, std::size_t n, std::size_t from = 0);
  // Thread `worker`'s next chunk of round `generation`, from its own share or (steal) the others';
  // false when there is none.
  bool claim(std::uint32_t generation, int worker, std::size_t block, bool steal, std::size_t& begin, std::size_t& end);

 private:
  struct alignas(64) Share {
    std::atomic<std::uint64_t> word{0};
  };
  std::unique_ptr<Share[]> share_;
  int threads_;
};

class ThreadPool {
 public:
  using ChunkFn = std::function<void(std::size_t begin, std::size_t end, int worker)>;

  // threads <= 0 means default_threads() (all hardware threads unless SWARMTRACK_THREADS says otherwise).
  explicit ThreadPool(int threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }  // workers plus the caller
  // min_chunk: no chunk is smaller than this (except the last), and a batch of at most min_chunk items
  // runs on the calling thread alone (waking a worker would cost more than it saves).
  void run(std::size_t n, const ChunkFn& fn, std::size_t min_chunk = 1);
  // The threads of a run_team call. sync() returns once every thread of the team has called it: a spin
  // barrier, as the rounds of a search are microseconds apart (a sleep and wake-up costs tens). An
  // exception on one thread ends the others' sync() too, and run_team rethrows it.
  class Team {
   public:
    int size() const { return size_; }
    void sync() { sync([] { return false; }); }
    // idle() runs while the others are still to come, until it returns false: work that may be done
    // early, for this thread alone (what it writes is published by the next sync, not this one). A
    // template, not a std::function: the search calls it every iteration, and its capture would be
    // allocated each time.
    template <typename Idle>
    void sync(Idle&& idle) {
      std::uint32_t phase;
      if (arrive(phase)) return;
      while (phase_.load(std::memory_order_acquire) == phase && idle()) {
      }
      wait(phase);
    }

   private:
    friend class ThreadPool;
    struct Cancelled {};
    // Counts this thread in; true when it came last and so released the others. Else phase is the
    // round to wait out.
    bool arrive(std::uint32_t& phase);
    void wait(std::uint32_t phase);
    int size_ = 1;
    alignas(64) std::atomic<int> arrived_{0};
    alignas(64) std::atomic<std::uint32_t> phase_{0};
    std::atomic<bool> cancelled_{false};
  };
  using TeamFn = std::function<void(Team& team, int worker)>;
  // fn(team, worker) on every thread of the pool at once (worker 0 = the caller); returns when all
  // have returned. For a loop of short parallel rounds with a barrier between them, instead of a
  // batch per round (each batch's start and end hand-offs cost about a microsecond). fn must not call
  // this pool's run() or run_team().
  void run_team(const TeamFn& fn);

  static int hardware_threads();
  // What threads <= 0 means: SWARMTRACK_THREADS from the environment if it is a positive number (read
  // once per process; e.g. 1 in each pytest-xdist worker, so the workers do not oversubscribe the
  // cores), else hardware_threads().
  static int default_threads();
  // The process's pool of this many threads (<= 0: all), created on first use. A tracking loop's
  // feature extraction, likelihood and search all take turns on it: with a pool each, the idle one's
  // spinning threads would compete for the cores with the busy one's. Never call run() from inside a
  // chunk of the same pool (the batch would wait for itself).
  static std::shared_ptr<ThreadPool> shared(int threads);

 private:
  void worker_loop(int worker);
  // Claims and runs chunks of batch `generation` until none is left (or a newer batch has started).
  void run_chunks(std::uint32_t generation, int worker);
  // Runs items [begin, end) of the n in the batch, records an exception, counts them done.
  void run_chunk(std::size_t begin, std::size_t end, std::size_t n, int worker);
  // The batch's set-up, shared by run() and run_team() (team: each thread its own index, claimed from
  // shares_): publishes fn for n items and joins in.
  void run_batch(std::size_t n, const ChunkFn& fn, std::size_t min_chunk, bool team);

  std::vector<std::thread> workers_;
  // The batch: generation (high 32 bits) and the next unclaimed index (low 32 bits) in one word, so a
  // worker that wakes late for an old batch cannot claim work of a newer one. Publishing a new
  // generation (release) makes the job fields below visible to the workers that see it (acquire).
  std::atomic<std::uint64_t> ticket_{0};
  std::atomic<const ChunkFn*> job_{nullptr};
  std::atomic<std::size_t> n_{0}, min_chunk_{1};
  std::atomic<bool> team_batch_{false};
  Shares shares_;  // a team batch's indices, opened under the batch's generation
  Team team_;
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
