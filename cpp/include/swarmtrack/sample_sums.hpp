// Sums of (255 - v)^2 over many sample points of one uint8 map: the inner loop of the likelihood.
//
// Sample lines (16.16 fixed-point start and step, lying inside the image) are turned into pixel indices
// in a buffer, and the buffer is summed in one pass; with AVX-512 both passes run 16 samples at a time
// (the sum with gathers). The sums are exact integers, so every variant gives the same result.
#pragma once

#include <cstdint>

namespace swarmtrack {

class SampleSums {
 public:
  static constexpr int kCapacity = 4096;  // indices buffered before a pass over the map

  // vectorised = false: the portable scalar loops whatever the CPU (for tests).
  SampleSums(const std::uint8_t* map, int width, bool vectorised = true);
  SampleSums(const SampleSums&) = delete;
  SampleSums& operator=(const SampleSums&) = delete;

  // Adds n samples at pixel (U_k >> 16, V_k >> 16), U_k = u0 + k du, V_k = v0 + k dv, all inside the map.
  void add_line(std::int32_t u0, std::int32_t v0, std::int32_t du, std::int32_t dv, int n) {
    if (n <= 0) return;
    if (n > kCapacity) return add_long_line(u0, v0, du, dv, n);
    if (size_ + n > kCapacity) flush();
    write_(index_ + size_, u0, v0, du, dv, n, width_);
    size_ += n;
  }
  // The sum over every sample added so far.
  std::uint64_t total() {
    flush();
    return sum_;
  }

 private:
  void flush();
  void add_long_line(std::int32_t u0, std::int32_t v0, std::int32_t du, std::int32_t dv, int n);

  using WriteFn = void (*)(std::int32_t*, std::int32_t, std::int32_t, std::int32_t, std::int32_t, int, int);
  using SumFn = std::uint64_t (*)(const std::uint8_t*, const std::int32_t*, int);
  const std::uint8_t* map_;
  int width_;
  WriteFn write_;  // the best variant for the CPU
  SumFn sum_fn_;
  int size_ = 0;
  std::uint64_t sum_ = 0;
  // 16 spare slots: the vector path writes whole groups of 16 past the last sample.
  alignas(64) std::int32_t index_[kCapacity + 16];
};

}  // namespace swarmtrack
