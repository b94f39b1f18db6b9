// The single-value entry points of the Box-Muller arithmetic, for tests; the many-block draws
// (philox_normals, philox_uniforms) are per-level kernels (cpp/kernels/normal_kernels.cpp).
#include "swarmtrack/normal_kernels.hpp"
#include "swarmtrack/normals.hpp"

namespace swarmtrack {

using normal_kernels::angle_uniform;
using normal_kernels::cos_sin_turn;
using normal_kernels::log_unit;
using normal_kernels::radius_uniform;

float unit_log(float x) { return log_unit(x); }
void turn_cos_sin(float t, float& c, float& s) { cos_sin_turn(t, c, s); }
float box_muller_radius_uniform(std::uint32_t x) { return radius_uniform(x); }
float box_muller_angle_uniform(std::uint32_t x) { return angle_uniform(x); }

}  // namespace swarmtrack
