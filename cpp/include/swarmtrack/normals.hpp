// Many Philox4x32-10 blocks at a time, as uniforms or as standard normals: the one definition every
// multi-block draw uses.
#pragma once

#include <cstdint>

namespace swarmtrack {

// Counters of one draw: (frame, particle, iteration, stream | attempt | block); block b's four words
// x0..x3 become normals 4b .. 4b + 3 by Box-Muller in single precision on the pairs (x0, x1), (x2, x3):
// z = sqrt(-2 log u) (cos, sin)(2 pi t), u = ((x_first >> 9) + 1/2) / 2^23, t = (x_second >> 8) / 2^24,
// each normal the exact double product of the float radius and the float cosine or sine.
constexpr int kMaxNormalBlocks = 32;

// out[0 .. 4 blocks): blocks 0 .. blocks - 1 of the counter (c0, c1, c2, c3) under key (k0, k1), with
// the block index in the low 16 bits of c3 (which hold 0 on entry). blocks <= kMaxNormalBlocks.
void philox_normals(std::uint32_t k0, std::uint32_t k1, std::uint32_t c0, std::uint32_t c1, std::uint32_t c2,
                    std::uint32_t c3, int blocks, double* out);

// out[0 .. 4 blocks): the uniforms (x + 0.5) / 2^32 of the same blocks.
void philox_uniforms(std::uint32_t k0, std::uint32_t k1, std::uint32_t c0, std::uint32_t c1, std::uint32_t c2,
                     std::uint32_t c3, int blocks, double* out);

// The uniforms, log, cos and sin that philox_normals uses, one value at a time, for tests.
float box_muller_radius_uniform(std::uint32_t x);  // ((x >> 9) + 1/2) / 2^23
float box_muller_angle_uniform(std::uint32_t x);   // (x >> 8) / 2^24
float unit_log(float x);                           // x in (0, 1]
void turn_cos_sin(float t, float& c, float& s);    // angle 2 pi t, t in [0, 1]

}  // namespace swarmtrack
