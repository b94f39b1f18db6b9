#include "swarmtrack/sample_cost.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace swarmtrack {

SampleCost SampleCost::power(double exponent) {
  if (!(std::isfinite(exponent) && exponent > 0 && exponent <= 16))
    throw std::invalid_argument("cost exponent must be in (0, 16], got " + std::to_string(exponent));
  SampleCost c;
  c.squared_miss = exponent == 2.0;
  for (int v = 0; v < 256; ++v) {
    const int miss = 255 - v;
    // Exact integers for the paper's square; otherwise rounded the way the NumPy reference rounds.
    c.value[v] = c.squared_miss ? static_cast<std::uint32_t>(miss * miss)
                                : static_cast<std::uint32_t>(std::nearbyint(kScale * std::pow(miss / 255.0, exponent)));
  }
  return c;
}

}  // namespace swarmtrack
