// What one likelihood sample costs, as a function of the map value under it: one table per term (edges,
// silhouettes), built once from the likelihood's options and handed to every path that sums samples
// (the vector passes of sample_sums, the checked and recording paths of likelihood.cpp, the NumPy
// reference), so the two terms may use different costs.
//
// Costs are integers (value[v] / scale is the cost of map value v), so sums are exact and every order and
// vector width gives the same bits. The paper's (1 - p)^2 with p = v / 255 is value[v] = (255 - v)^2 over
// scale 255^2.
#pragma once

#include <array>
#include <cstdint>

namespace swarmtrack {

struct SampleCost {
  // Most a sample may cost: the vector passes add 32-bit lanes and spill to 64 bits on a schedule set by it.
  static constexpr std::uint32_t kMaxValue = 255 * 255;
  static constexpr double kScale = 255.0 * 255.0;

  std::array<std::uint32_t, 256> value{};  // cost of map value v, in units of 1 / kScale
  bool squared_miss = false;               // value[v] == (255 - v)^2: the vector passes compute it instead of a gather

  // (1 - v / 255)^exponent in units of 1 / 255^2, rounded to the nearest integer; exponent 2 (the
  // paper's) is exactly (255 - v)^2. Throws std::invalid_argument unless 0 < exponent <= 16.
  static SampleCost power(double exponent);
  // A sample outside the image (or of a limb that cannot be seen) counts as map value 0.
  std::uint32_t outside() const { return value[0]; }
};

}  // namespace swarmtrack
