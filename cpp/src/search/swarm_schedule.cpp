#include "swarmtrack/search/swarm_schedule.hpp"

#include <cstdint>

namespace swarmtrack {

SwarmSchedule::SwarmSchedule(ThreadPool& pool) : pool_(&pool), claims_(pool.size()) {}

void SwarmSchedule::run(int n, int rounds, int width, Draw draw, const std::function<void(Thread&)>& frame) {
  n_ = n, rounds_ = rounds, width_ = width;
  draw_ = std::move(draw);
  ahead_.resize(static_cast<std::size_t>(2 * n * width));
  drawn_for_.assign(static_cast<std::size_t>(2 * n), -1);  // last frame's draws are not this frame's
  best_.resize(static_cast<std::size_t>(2 * threads()));
  pool_->run_team([&](ThreadPool::Team& team, int w) {
    Thread me(*this, team, w);
    frame(me);
  });
}

SwarmSchedule::Thread::Thread(SwarmSchedule& schedule, ThreadPool::Team& team, int w)
    : schedule_(schedule),
      team_(team),
      w_(w),
      lo_(w * schedule.n_ / schedule.threads()),
      hi_((w + 1) * schedule.n_ / schedule.threads()),
      randoms_(static_cast<std::size_t>(schedule.width_)) {}

void SwarmSchedule::Thread::open_claims(int tail) {
  schedule_.claims_.open(w_, static_cast<std::uint32_t>(round_), static_cast<std::size_t>(schedule_.n_),
                         static_cast<std::size_t>(tail));
}

bool SwarmSchedule::Thread::claim(int& begin, int& end) {
  std::size_t b, e;
  if (!schedule_.claims_.claim(static_cast<std::uint32_t>(round_), w_, kBlock, true, b, e)) return false;
  begin = static_cast<int>(b), end = static_cast<int>(e);
  return true;
}

const double* SwarmSchedule::Thread::randoms(int i) {
  const std::size_t k = schedule_.ahead_slot(round_, i);
  if (schedule_.drawn_for_[k] == round_) return schedule_.ahead_randoms(k);
  schedule_.draw_(round_, i, randoms_.data());
  return randoms_.data();
}

bool SwarmSchedule::Thread::draw_ahead() {
  const int next = round_ + 1;
  if (next >= schedule_.rounds_ || next_ahead_ >= hi_) return false;
  const std::size_t k = schedule_.ahead_slot(next, next_ahead_);
  schedule_.draw_(next, next_ahead_, schedule_.ahead_randoms(k));
  schedule_.drawn_for_[k] = next;
  ++next_ahead_;
  return true;
}

void SwarmSchedule::Thread::wait_for_all() {
  team_.sync([this] { return draw_ahead(); });
}

const SwarmSchedule::Best& SwarmSchedule::Thread::best(const Eigen::VectorXd& values, const RowMatrixXd& poses) {
  Best* set = &schedule_.best_[static_cast<std::size_t>(parity_ * schedule_.threads())];
  parity_ ^= 1;
  Best& mine = set[w_];
  mine.index = -1;
  for (int i = lo_; i < hi_; ++i)
    if (mine.index < 0 || values[i] > mine.value) mine.index = i, mine.value = values[i];
  if (mine.index >= 0) std::copy_n(poses.row(mine.index).data(), kDof, mine.pose);
  wait_for_all();
  // The first share's on a tie, so the first particle's.
  const Best* top = nullptr;
  for (int k = 0; k < schedule_.threads(); ++k)
    if (set[k].index >= 0 && (!top || set[k].value > top->value)) top = &set[k];
  return *top;
}

}  // namespace swarmtrack
