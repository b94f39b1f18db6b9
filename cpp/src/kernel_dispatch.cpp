// Picks the kernels (cpp/kernels) compiled for the best instruction-set level the running CPU supports,
// at most SWARMTRACK_CPU_LEVEL: one table for every per-level kernel, so one level for all of them (the
// explicit AVX-512 and AVX2 kernels included: the limit test, the edge-map rows, the sample sums and the
// body model's 8-pose lanes).
#include "swarmtrack/kernel_dispatch.hpp"

#include "swarmtrack/normals.hpp"
#include "swarmtrack/simd.hpp"
#include "swarmtrack/types.hpp"

namespace swarmtrack {

static_assert(search_kernels::kDof == kDof, "the search kernels loop over the pose's parameters");
static_assert(limit_kernels::kDof == kDof, "the limit test compares the pose's parameters");
static_assert(kinematics_kernels::kDof == kDof && kinematics_kernels::kLengths == kLengths,
              "the kinematics' lanes read the pose's parameters and the shape's lengths");
static_assert(self_intersection_kernels::kLimbs == kLimbs, "the self-intersection lanes test the limbs");

namespace kernels {

#define SWARMTRACK_VARIANT(isa, level, name)                                                                 \
  Variant {                                                                                                \
    outline::isa::outline, outline::isa::columns, outline::isa::grid_lines, outline::isa::list_camera,     \
        angles::isa::cos_sin, search_kernels::isa::clamp_and_move, search_kernels::isa::eq4_velocity,      \
        search_kernels::isa::constricted_velocity, image_kernels::isa::rgb_to_grey_row,                    \
        image_kernels::isa::mask_to_silhouette, background_kernels::isa::claimed_values,                   \
        background_kernels::isa::classify_grey, background_kernels::isa::classify_float,                   \
        normal_kernels::isa::philox_normals, normal_kernels::isa::philox_uniforms, coverage::isa::covered,  \
        limit_kernels::isa::within_limits, edge_row_kernels::isa::rows, sample_sum_kernels::isa::sums,      \
        kinematics_kernels::isa::forward_kinematics, self_intersection_kernels::isa::lanes, level, name     \
  }

Variant for_level(int level) {
#ifdef SWARMTRACK_KERNELS_PER_LEVEL
  if (level >= 4) return SWARMTRACK_VARIANT(isa_v4, 4, "x86-64-v4");
  if (level >= 3) return SWARMTRACK_VARIANT(isa_v3, 3, "x86-64-v3");
  return SWARMTRACK_VARIANT(isa_v2, 2, "x86-64-v2");
#else
  (void)level;
  return SWARMTRACK_VARIANT(isa_portable, 0, "portable");
#endif
}
#undef SWARMTRACK_VARIANT

}  // namespace kernels

using kernels::chosen;

namespace outline {
void outline(const Params& p, const Frames& f, Lanes& lanes) { chosen().outline(p, f, lanes); }
void columns(const Lanes& lanes, const Columns& c) { chosen().columns(lanes, c); }
int grid_lines(const Lanes& lanes, int last, GridCursor& at, const LineSlots& out, int room) {
  return chosen().grid_lines(lanes, last, at, out, room);
}
CameraListing list_camera(const Lanes& lanes, int base, bool edges, const LineSlots& out) {
  return chosen().list_camera(lanes, base, edges, out);
}
const char* kernel_level() { return chosen().name; }
}  // namespace outline

namespace coverage {
int covered(const outline::Lanes& lanes, int base, const Points& points) {
  return chosen().covered(lanes, base, points);
}
}  // namespace coverage

namespace angles {
bool cos_sin(const double* angle, double* cosine, double* sine) { return chosen().cos_sin(angle, cosine, sine); }
}  // namespace angles

namespace search_kernels {
void clamp_and_move(const double* vmax, double* v, double* x) { chosen().clamp_and_move(vmax, v, x); }
void eq4_velocity(const double* r, const double* P, double beta, const double* x, const double* pbest,
                  const double* gbest, double* v) {
  chosen().eq4_velocity(r, P, beta, x, pbest, gbest, v);
}
void constricted_velocity(const double* u, double chi, double c1, double c2, const double* x, const double* pbest,
                          const double* gbest, double* v) {
  chosen().constricted_velocity(u, chi, c1, c2, x, pbest, gbest, v);
}
}  // namespace search_kernels

namespace image_kernels {
void rgb_to_grey_row(const std::uint8_t* rgb, std::size_t n, std::uint8_t* out) { chosen().rgb_to_grey_row(rgb, n, out); }
void mask_to_silhouette(const std::uint8_t* mask, std::size_t n, std::uint8_t* out) {
  chosen().mask_to_silhouette(mask, n, out);
}
}  // namespace image_kernels

namespace background_kernels {
void claimed_values(float mean, float inv_var, float tau, std::uint8_t* claim) {
  chosen().claimed_values(mean, inv_var, tau, claim);
}
void classify_grey(const std::uint8_t* x, const std::uint8_t* iv, int n, std::size_t P, std::uint8_t* out) {
  chosen().classify_grey(x, iv, n, P, out);
}
void classify_float(const std::uint8_t* data, int C, int K, std::size_t P, const float* mean, const float* inv_var,
                    const float* tau, std::uint8_t* out) {
  chosen().classify_float(data, C, K, P, mean, inv_var, tau, out);
}
}  // namespace background_kernels

void philox_normals(std::uint32_t k0, std::uint32_t k1, std::uint32_t c0, std::uint32_t c1, std::uint32_t c2,
                    std::uint32_t c3, int blocks, double* out) {
  chosen().philox_normals(k0, k1, c0, c1, c2, c3, blocks, out);
}
void philox_uniforms(std::uint32_t k0, std::uint32_t k1, std::uint32_t c0, std::uint32_t c1, std::uint32_t c2,
                     std::uint32_t c3, int blocks, double* out) {
  chosen().philox_uniforms(k0, k1, c0, c1, c2, c3, blocks, out);
}

}  // namespace swarmtrack
