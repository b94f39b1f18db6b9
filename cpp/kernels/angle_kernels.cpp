// Compiled once per instruction-set level with -DSWARMTRACK_ISA=<namespace> (see CMakeLists.txt).
#include <cmath>

#include "swarmtrack/angle_kernels.hpp"

#ifndef SWARMTRACK_ISA
#error "compile with -DSWARMTRACK_ISA=isa_<level>"
#endif

namespace swarmtrack::angles::SWARMTRACK_ISA {

bool cos_sin(const double* __restrict angle, double* __restrict cosine, double* __restrict sine) {
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  // pi/2 in three parts (fdlibm's pio2_1, pio2_2, pio2_2t): k times each of the first two is exact for
  // |k| < 2^20.
  constexpr double kPio2Hi = 1.57079632673412561417e+00, kPio2Mid = 6.07710050630396597660e-11,
                   kPio2Lo = 2.02226624879595063154e-21;
  constexpr double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
                   S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
                   S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  constexpr double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
                   C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
                   C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  constexpr double kRound = 6755399441055744.0;  // 1.5 * 2^52: x + kRound - kRound is x rounded to an integer
  int out_of_range = 0;
  for (int i = 0; i < kLanes; ++i) {
    const double a = angle[i];
    out_of_range |= !(std::fabs(a) <= kMaxAngle);
    const double k = (a * kTwoOverPi + kRound) - kRound;  // a = k pi/2 + r, |r| <= pi/4
    // k mod 4, from floor(k / 4) = round(k / 4 - 3/8) (k / 4 has a fraction of 0, 1/4, 1/2 or 3/4).
    const double quadrant = k - 4.0 * (((0.25 * k - 0.375) + kRound) - kRound);
    const double r = ((a - k * kPio2Hi) - k * kPio2Mid) - k * kPio2Lo;
    const double z = r * r;
    const double sin_r = r + z * r * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    const double half_z = 0.5 * z, w = 1.0 - half_z;  // cos r = w + the rest, w's rounding error put back
    const double cos_r =
        w + (((1.0 - w) - half_z) + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6))))));
    const bool odd = quadrant == 1.0 || quadrant == 3.0;
    const double s = odd ? cos_r : sin_r, c = odd ? sin_r : cos_r;
    sine[i] = quadrant >= 2.0 ? -s : s;
    cosine[i] = quadrant == 1.0 || quadrant == 2.0 ? -c : c;
  }
  return out_of_range == 0;
}

}  // namespace swarmtrack::angles::SWARMTRACK_ISA
