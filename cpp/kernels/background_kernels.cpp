// Compiled once per instruction-set level with -DSWARMTRACK_ISA=<namespace> (see CMakeLists.txt).
#include "swarmtrack/background_kernels.hpp"

#include <algorithm>

#ifndef SWARMTRACK_ISA
#error "compile with -DSWARMTRACK_ISA=isa_<level>"
#endif

namespace swarmtrack::background_kernels::SWARMTRACK_ISA {

void claimed_values(float mean, float inv_var, float tau, std::uint8_t* claim) {
  for (int x = 0; x < 256; ++x) {
    const float d = static_cast<float>(x) - mean;
    float d2 = 0;
    d2 += d * d * inv_var;
    claim[x] = d2 <= tau;
  }
}

void classify_grey(const std::uint8_t* x, const std::uint8_t* iv, int n, std::size_t P, std::uint8_t* out) {
  constexpr std::size_t kBlock = 4096;  // out stays in L1 across the intervals
  for (std::size_t b = 0; b < P; b += kBlock) {
    const std::size_t e = std::min(P, b + kBlock);
    for (int i = 0; i < n; ++i) {
      const std::uint8_t* lo = iv + (2 * i) * P;
      const std::uint8_t* hi = lo + P;
      if (i == 0)
        for (std::size_t p = b; p < e; ++p) out[p] = (x[p] >= lo[p]) & (x[p] <= hi[p]) ? 0 : 255;
      else
        for (std::size_t p = b; p < e; ++p) out[p] &= (x[p] >= lo[p]) & (x[p] <= hi[p]) ? 0 : 255;
    }
  }
}

// The float test, vectorised over blocks of pixels: per pixel and component the same expression in the
// same order as ever (d2 = ((0 + d0 d0 iv0) + d1 d1 iv1) + ..., never contracted). The first claiming
// component used to stop the search; an OR over all components gives the same answer.
void classify_float(const std::uint8_t* data, int C, int K, std::size_t P, const float* mean, const float* inv_var,
                    const float* tau, std::uint8_t* out) {
  constexpr std::size_t kBlock = 256;
  float x[3][kBlock], d2[kBlock];
  std::uint8_t bg[kBlock];
  for (std::size_t b = 0; b < P; b += kBlock) {
    const std::size_t n = std::min(kBlock, P - b);
    for (int c = 0; c < C; ++c)
      for (std::size_t i = 0; i < n; ++i) x[c][i] = data[(b + i) * C + c];
    for (std::size_t i = 0; i < n; ++i) bg[i] = 0;
    for (int j = 0; j < K; ++j) {
      for (std::size_t i = 0; i < n; ++i) d2[i] = 0;
      for (int c = 0; c < C; ++c) {
        const float* m = mean + (j * C + c) * P + b;
        const float* v = inv_var + (j * C + c) * P + b;
        for (std::size_t i = 0; i < n; ++i) {
          const float d = x[c][i] - m[i];
          d2[i] += d * d * v[i];
        }
      }
      const float* t = tau + j * P + b;
      for (std::size_t i = 0; i < n; ++i) bg[i] |= d2[i] <= t[i];
    }
    for (std::size_t i = 0; i < n; ++i) out[b + i] = bg[i] ? 0 : 255;
  }
}

}  // namespace swarmtrack::background_kernels::SWARMTRACK_ISA
