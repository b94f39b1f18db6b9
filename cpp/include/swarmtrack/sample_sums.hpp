// Sums of a sample cost (sample_cost.hpp) over many sample points of one uint8 map: the inner loop of the
// likelihood.
//
// Sample lines (16.16 fixed-point start and step and a sample count, lying inside the image) are listed
// (structure of arrays) and the list is summed in one pass. With AVX-512 each of 16 lanes walks one line,
// a sample per iteration, and the lanes gather their pixels together; a lane whose line has ended takes
// the next line of the list (an expanding load), so the gathers stay full however short the lines are
// (edge lines have ~15 samples, silhouette grid columns ~8) and no index buffer is written and read back.
// The paper's cost (255 - v)^2 is computed in the lanes; any other cost table is gathered per sample.
// The vector passes are per-level kernels (sample_sum_kernels.hpp) under the one dispatch.
// The sums are exact integers, so every variant and every order gives the same result.
#pragma once

#include <cstdint>

#include "swarmtrack/sample_cost.hpp"
#include "swarmtrack/sample_sum_kernels.hpp"

namespace swarmtrack {

// Where a writer of many lines puts them: count entries from these pointers on.
struct LineSlots {
  std::int32_t *u0, *v0, *du, *dv, *n;
};

class SampleSums {
 public:
  static constexpr int kCapacity = 256;  // lines listed before a pass over the map

  // The pass for the dispatched x86-64 level, at most max_level (AVX-512 at 4, AVX2 at 3, else the
  // portable scalar loop), so tests can compare them; cost must outlive this object.
  SampleSums(const std::uint8_t* map, int width, const SampleCost& cost, int max_level = 4);
  SampleSums(const SampleSums&) = delete;
  SampleSums& operator=(const SampleSums&) = delete;

  // Adds n samples at pixel (U_k >> 16, V_k >> 16), U_k = u0 + k du, V_k = v0 + k dv, all inside the map
  // (whose width and height are below 2^15).
  void add_line(std::int32_t u0, std::int32_t v0, std::int32_t du, std::int32_t dv, int n) {
    if (n <= 0) return;  // the vector pass relies on every listed line having samples
    if (count_ == kCapacity) flush();
    u0_[count_] = u0, v0_[count_] = v0, du_[count_] = du, dv_[count_] = dv, n_[count_] = n;
    ++count_;
  }
  // For writers of many lines at once (the silhouette grids): room() lines fit at free_slots(); after
  // writing k of them (each with n >= 1), commit(k). flush() makes all the room.
  int room() const { return kCapacity - count_; }
  LineSlots free_slots() { return {u0_ + count_, v0_ + count_, du_ + count_, dv_ + count_, n_ + count_}; }
  void commit(int k) { count_ += k; }
  void flush();
  // The sum of the cost over every sample added so far.
  std::uint64_t total() {
    flush();
    return sum_;
  }

  // The pass over a list of count lines (each with n >= 1 samples); the best variant for the CPU.
  using SumFn = sample_sum_kernels::Sum;

 private:
  const std::uint8_t* map_;
  int width_;
  const std::uint32_t* cost_;
  SumFn sum_fn_;
  int count_ = 0;
  std::uint64_t sum_ = 0;
  // 8 entries of room past the last line: the AVX2 pass loads whole vectors of entries.
  static constexpr int kRoom = kCapacity + 8;
  alignas(64) std::int32_t u0_[kRoom], v0_[kRoom], du_[kRoom], dv_[kRoom], n_[kRoom];
};

}  // namespace swarmtrack
