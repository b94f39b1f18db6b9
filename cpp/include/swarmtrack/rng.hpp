// Counter-based random numbers (Philox4x32-10, Salmon et al. 2011): every draw is a pure function
// of (seed, frame, particle, iteration, stream, attempt, index), so results do not depend on the
// thread count or on the order in which particles are processed, and the NumPy reference can
// reproduce them exactly.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "swarmtrack/normals.hpp"

namespace swarmtrack {

using Philox4x32 = std::array<std::uint32_t, 4>;

inline Philox4x32 philox4x32_10(Philox4x32 ctr, std::uint32_t k0, std::uint32_t k1) {
  for (int round = 0; round < 10; ++round) {
    const std::uint64_t p0 = std::uint64_t{0xD2511F53u} * ctr[0];
    const std::uint64_t p1 = std::uint64_t{0xCD9E8D57u} * ctr[2];
    ctr = {static_cast<std::uint32_t>(p1 >> 32) ^ ctr[1] ^ k0, static_cast<std::uint32_t>(p1),
           static_cast<std::uint32_t>(p0 >> 32) ^ ctr[3] ^ k1, static_cast<std::uint32_t>(p0)};
    k0 += 0x9E3779B9u;
    k1 += 0xBB67AE85u;
  }
  return ctr;
}

// What a draw is for: separate streams never share numbers.
enum class Stream : std::uint32_t {
  kPropagate = 1,   // diffusion noise of a particle
  kResample = 2,    // systematic resampling offset
  kVelocity = 3,    // r1, r2, r3 of a PSO velocity
  kReplace = 4,     // choice of a valid particle to replace an invalid one
  kCrossover = 5,   // crossover decisions (APF, swarms)
  kPartSpread = 6,  // which particle re-spreads which limb (swarms)
};

class CounterRng {
 public:
  explicit CounterRng(std::uint64_t seed) : k0_(static_cast<std::uint32_t>(seed)), k1_(static_cast<std::uint32_t>(seed >> 32)) {}

  // Four uniforms in (0, 1) of block `block`.
  std::array<double, 4> uniforms(std::uint32_t frame, std::uint32_t particle, std::uint32_t iteration, Stream stream,
                                 std::uint32_t attempt, std::uint32_t block) const {
    const Philox4x32 x = philox4x32_10({frame, particle, iteration, word(stream, attempt, block)}, k0_, k1_);
    constexpr double scale = 1.0 / 4294967296.0;
    return {(x[0] + 0.5) * scale, (x[1] + 0.5) * scale, (x[2] + 0.5) * scale, (x[3] + 0.5) * scale};
  }

  double uniform(std::uint32_t frame, std::uint32_t particle, std::uint32_t iteration, Stream stream,
                 std::uint32_t attempt = 0) const {
    return uniforms(frame, particle, iteration, stream, attempt, 0)[0];
  }

  // n uniforms in (0, 1): block b gives uniforms 4b .. 4b + 3 (as uniforms(..., b)).
  void uniforms(std::uint32_t frame, std::uint32_t particle, std::uint32_t iteration, Stream stream,
                std::uint32_t attempt, double* out, int n) const {
    draw(philox_uniforms, frame, particle, iteration, stream, attempt, out, n);
  }

  // n standard normals (normals.hpp): block b of the counters gives normals 4b .. 4b + 3.
  void normals(std::uint32_t frame, std::uint32_t particle, std::uint32_t iteration, Stream stream,
               std::uint32_t attempt, double* out, int n) const {
    draw(philox_normals, frame, particle, iteration, stream, attempt, out, n);
  }
  // Blocks that hold n values.
  static constexpr int blocks_for(int n) { return (n + 3) / 4; }
  // The same normals as whole blocks, straight into out[0 .. 4 blocks) (no copy: the PSO velocity
  // draws 93 normals per particle and pass).
  void normal_blocks(std::uint32_t frame, std::uint32_t particle, std::uint32_t iteration, Stream stream,
                     std::uint32_t attempt, double* out, int blocks) const {
    if (blocks < 0 || blocks > kMaxNormalBlocks)
      throw std::invalid_argument("CounterRng: at most " + std::to_string(kMaxNormalBlocks) + " blocks per call");
    philox_normals(k0_, k1_, frame, particle, iteration, word(stream, attempt, 0), blocks, out);
  }

 private:
  // The first n values of whole blocks drawn by `blocks` (philox_uniforms or philox_normals).
  template <typename Blocks>
  void draw(Blocks blocks, std::uint32_t frame, std::uint32_t particle, std::uint32_t iteration, Stream stream,
            std::uint32_t attempt, double* out, int n) const {
    if (n < 0 || n > 4 * kMaxNormalBlocks)
      throw std::invalid_argument("CounterRng: at most " + std::to_string(4 * kMaxNormalBlocks) + " draws per call");
    double values[4 * kMaxNormalBlocks];
    blocks(k0_, k1_, frame, particle, iteration, word(stream, attempt, 0), (n + 3) / 4, values);
    std::copy_n(values, n, out);
  }
  static std::uint32_t word(Stream stream, std::uint32_t attempt, std::uint32_t block) {
    return (static_cast<std::uint32_t>(stream) << 24) | ((attempt & 0xFFu) << 16) | (block & 0xFFFFu);
  }

  std::uint32_t k0_, k1_;
};

}  // namespace swarmtrack
