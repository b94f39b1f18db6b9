// How a swarm search (swarm.cpp) runs on the thread pool; nothing of the algorithm itself.
//
// The search's frame runs on every thread of the pool at once, as a team: each step goes over the
// whole swarm, and each thread does its share of the particles, [w n / T, (w + 1) n / T), the same in
// every round so that a thread's cache keeps its particles. The schedule owns what makes that fast:
// the claims that spread the last block of each share over the threads (so they end a round together),
// the velocity random numbers a thread draws ahead while it waits for the others, and the barriers.
// Which thread does what changes no result: a step computes each particle from its own values and
// random numbers (keyed by round and particle), and the global best is the first best in particle
// order, so results are the same bits on any thread count. Two barriers an iteration (the ends of
// move_and_score and best), rather than a batch over the pool per step and serial steps on the calling
// thread: a batch's start and end hand-offs cost about a microsecond each.
#pragma once

#include <algorithm>
#include <functional>
#include <vector>

#include "swarmtrack/thread_pool.hpp"
#include "swarmtrack/types.hpp"

namespace swarmtrack {

class SwarmSchedule {
 public:
  // The most particles a swarm may have: the claims index them in 16 bits.
  static constexpr int kMaxParticles = static_cast<int>(Shares::kMaxItems);
  // Particles moved and checked together (the hard prior's block, Tracker::kScoreBlock).
  static constexpr int kBlock = 16;
  // Particle i's random numbers for round r into out, keyed by (r, i) only.
  using Draw = std::function<void(int r, int i, double* out)>;
  // The best of a round: the value, its particle and a copy of its pose.
  struct alignas(64) Best {
    double value = 0;
    int index = -1;
    double pose[kDof];
  };
  class Thread;

  explicit SwarmSchedule(ThreadPool& pool);
  int threads() const { return pool_->size(); }
  // frame(thread) on every thread of the pool at once, for a swarm of n <= kMaxParticles particles and
  // at most `rounds` rounds, whose moves after round 0 use `width` random numbers per particle from draw.
  void run(int n, int rounds, int width, Draw draw, const std::function<void(Thread&)>& frame);

 private:
  ThreadPool* pool_;
  Shares claims_;  // each share's last block, open to every thread for scoring
  int n_ = 0, rounds_ = 0, width_ = 0;
  Draw draw_;
  // Random numbers drawn ahead: ahead_randoms(k) are particle i's for round drawn_for_[k], k =
  // ahead_slot(r, i), by the round's parity (two: one round's are read while the next's are drawn).
  std::size_t ahead_slot(int r, int i) const { return static_cast<std::size_t>((r % 2) * n_ + i); }
  double* ahead_randoms(std::size_t k) { return &ahead_[k * static_cast<std::size_t>(width_)]; }
  std::vector<double> ahead_;
  std::vector<int> drawn_for_;
  // Each thread's best of its share, twice over (by the parity of the call), so that a thread may
  // write the next round's while another still reads this round's.
  std::vector<Best> best_;
};

// One thread's part of the team. Every thread calls the same steps in the same order.
class SwarmSchedule::Thread {
 public:
  int index() const { return w_; }

  // Round r's moves and scores of every particle, back once all are done. This thread moves its share
  // in blocks of at most kBlock: move(i) moves particle i and returns its pose, check(poses, b, e)
  // checks block [b, e) (poses[k]: particle b + k's), score(b, e) scores it. The last block of each
  // share is scored only after its check, through the claims: its owner from the front, the others from
  // the back once done with theirs, so that the threads end together.
  template <typename Move, typename Check, typename Score>
  void move_and_score(int r, Move&& move, Check&& check, Score&& score) {
    round_ = r;
    next_ahead_ = lo_;
    const int tail = std::max(lo_, hi_ - kBlock);
    for (int b = lo_; b < hi_;) {
      const int e = b < tail ? std::min(tail, b + kBlock) : hi_;
      const double* moved[kBlock];
      for (int i = b; i < e; ++i) moved[i - b] = move(i);
      check(moved, b, e);
      if (e <= tail) score(b, e);
      b = e;
    }
    open_claims(tail);
    int b, e;
    while (claim(b, e)) score(b, e);
    wait_for_all();
  }
  // Particle i's random numbers for the round being moved (drawn ahead by this thread, or now).
  const double* randoms(int i);
  // f(i) for each particle of this thread's share. f may write only those particles' values.
  template <typename F>
  void for_share(F&& f) const {
    for (int i = lo_; i < hi_; ++i) f(i);
  }
  // f() on one thread while the others go on: what it writes may be read after the next step that
  // waits for all (move_and_score, best).
  template <typename F>
  void once(F&& f) const {
    if (w_ == 0) f();
  }
  // The largest of values over the swarm (the first on a tie, as maxCoeff) with a copy of poses' row,
  // the same on every thread, back once all threads have asked. It stays as it is until the next call
  // but one, while the rows may change at once.
  const Best& best(const Eigen::VectorXd& values, const RowMatrixXd& poses);

 private:
  friend class SwarmSchedule;
  Thread(SwarmSchedule& schedule, ThreadPool::Team& team, int w);
  void open_claims(int tail);
  bool claim(int& begin, int& end);
  // The barrier: while the others are still to come, draws the next round's random numbers for this
  // share's first particles (the ones this thread moves first).
  void wait_for_all();
  bool draw_ahead();

  SwarmSchedule& schedule_;
  ThreadPool::Team& team_;
  const int w_, lo_, hi_;
  int round_ = 0;
  int next_ahead_ = 0;  // the next particle to draw ahead for
  int parity_ = 0;      // which of best_'s two sets the next best() writes
  std::vector<double> randoms_;  // a particle's random numbers drawn now
};

}  // namespace swarmtrack
