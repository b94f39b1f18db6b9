// Compiled once per instruction-set level with -DSWARMTRACK_ISA=<namespace> (see CMakeLists.txt); only
// the AVX-512 level has the vector test (limit_kernels.hpp), the other levels' TUs define a null entry.
#include "swarmtrack/limit_kernels.hpp"

#ifndef SWARMTRACK_ISA
#error "compile with -DSWARMTRACK_ISA=isa_<level>"
#endif

#if defined(__AVX512F__)
#include <immintrin.h>  // (simd.hpp includes it for GCC only)

#include <algorithm>

#include "swarmtrack/simd.hpp"  // <immintrin.h> without GCC 12's AVX-512 header warnings
#endif

namespace swarmtrack::limit_kernels::SWARMTRACK_ISA {

#if defined(__AVX512F__)
namespace {

// The search calls this for every particle of every pass. A NaN fails both compares, as in the loop of
// within_limits.
bool within_limits_avx512(const double* q, const double* lower, const double* upper) {
  __mmask8 outside = 0;
  for (int k = 0; k < kDof; k += 8) {
    const __mmask8 lanes = static_cast<__mmask8>(0xFFu >> std::max(0, k + 8 - kDof));
    const __m512d x = _mm512_maskz_loadu_pd(lanes, q + k);
    const __mmask8 above = _mm512_mask_cmp_pd_mask(lanes, x, _mm512_maskz_loadu_pd(lanes, lower + k), _CMP_GE_OQ);
    outside |= lanes & ~_mm512_mask_cmp_pd_mask(above, x, _mm512_maskz_loadu_pd(lanes, upper + k), _CMP_LE_OQ);
  }
  return outside == 0;
}

}  // namespace

const WithinLimits within_limits = within_limits_avx512;
#else
const WithinLimits within_limits = nullptr;
#endif

}  // namespace swarmtrack::limit_kernels::SWARMTRACK_ISA
