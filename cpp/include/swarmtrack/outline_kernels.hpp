// The vectorised part of the likelihood: for every limb of up to four cameras at once, the contour points
// of its cone, its two edge sample lines and the size of its silhouette grid; then the grid's columns.
//
// Data are laid out one lane per (camera, limb) (structure of arrays) and the loops have no branches, so
// the compiler vectorises them over lanes: 4 cameras x 10 limbs = 40 lanes are 5 whole vectors of 8
// doubles (one lane per limb and camera left 12-lane vectors, 17% of them padding, per camera).
// cpp/kernels/outline_kernels.cpp is compiled once per x86-64 level (x86-64-v2, -v3 = AVX2, -v4 =
// AVX-512) and the best one for the CPU is chosen at run time; every level performs the same IEEE
// operations in the same order (no FMA contraction), so all give bit-identical results.
#pragma once

#include <cstdint>

#include "swarmtrack/sample_sums.hpp"

namespace swarmtrack::outline {

constexpr int kLimbLanes = 10;       // lanes per camera: one per limb (kLimbs)
constexpr int kCamerasPerCall = 4;
constexpr int kLanes = kCamerasPerCall * kLimbLanes;  // lane k * kLimbLanes + l: limb l, k-th camera
constexpr int kLaneGroup = 8;        // lanes computed are rounded up to a multiple of this

// Per lane: its camera and its limb. Lanes from `lanes` on are not computed.
struct Params {
  double fx[kLanes], fy[kLanes], cx[kLanes], cy[kLanes], alpha[kLanes];
  double k1[kLanes], k2[kLanes], p1[kLanes], p2[kLanes], k3[kLanes];
  double R[9][kLanes], T[3][kLanes];  // cam_from_world, R row-major
  double max_r2[kLanes];              // the lens model is trusted for x^2 + y^2 up to this
  double width[kLanes], height[kLanes];  // image size, pixels
  double inv_edge_step[kLanes], inv_grid_step[kLanes];  // 1 / sampling step in pixels
  double cap[kLanes];                 // most samples on one line
  // The limb's cone length along its z, and the semi-axes (x, y) of its bottom and top end ellipses.
  double length[kLanes], a0[kLanes], b0[kLanes], a1[kLanes], b1[kLanes];
  int lanes;                          // lanes in use, a multiple of kLaneGroup
};

// In: each lane's limb frame in world coordinates (world_from_limb: R row-major, t), one pose.
struct Frames {
  double R[9][kLanes], t[3][kLanes];
};

struct Lanes {
  // Out: contour pixels [end: 0 bottom, 1 top][side], axis depths at the ends, usable (1) or not (0).
  double u[2][2][kLanes], v[2][2][kLanes], depth[2][kLanes], ok[kLanes];
  // Out: per side, the edge line from the bottom to the top contour point: sample count, 16.16 fixed
  // start and step (integral doubles), and whether both ends lie inside the image (1) or not (0).
  double edge_n[2][kLanes], edge_u0[2][kLanes], edge_v0[2][kLanes], edge_du[2][kLanes], edge_dv[2][kLanes];
  double edge_inside[2][kLanes];
  // Out: silhouette grid: samples along the limb (na) and columns across it (nw), all corners inside.
  double grid_na[kLanes], grid_nw[kLanes], grid_inv_na[kLanes], grid_inv_nw[kLanes], grid_inside[kLanes];
};

// Columns of the silhouette grids: column c is column j[c] of limb limb[c]; out: 16.16 start and step.
struct Columns {
  int count = 0;
  const std::int32_t* limb = nullptr;
  const std::int32_t* j = nullptr;
  double *u0 = nullptr, *v0 = nullptr, *du = nullptr, *dv = nullptr;
};

// Where grid_lines goes on: a lane and a column of its grid.
struct GridCursor {
  int lane = 0, j = 0;
};

#define SWARMTRACK_OUTLINE_KERNELS(isa)                                                      \
  namespace isa {                                                                            \
  void outline(const Params& p, const Frames& frames, Lanes& lanes);                         \
  void columns(const Lanes& lanes, const Columns& columns);                                  \
  int grid_lines(const Lanes& lanes, int last, GridCursor& at, const LineSlots& out, int room); \
  }
SWARMTRACK_OUTLINE_KERNELS(isa_v2)
SWARMTRACK_OUTLINE_KERNELS(isa_v3)
SWARMTRACK_OUTLINE_KERNELS(isa_v4)
SWARMTRACK_OUTLINE_KERNELS(isa_portable)
#undef SWARMTRACK_OUTLINE_KERNELS

// The best variant this build has for the running CPU.
void outline(const Params& p, const Frames& frames, Lanes& lanes);
void columns(const Lanes& lanes, const Columns& columns);
// The silhouette grid columns of the usable lanes from at.lane up to last whose grid lies inside the image
// (grid_inside), as the same 16.16 lines columns() gives, converted to int32, with grid_na samples each:
// from column at.j of lane at.lane on, in order, as many as fit in room (in whole groups of up to 8
// columns of one lane); at moves past them. Returns how many were written. One call per camera and map
// pass instead of a call per column: most grids have only 2-4 columns.
int grid_lines(const Lanes& lanes, int last, GridCursor& at, const LineSlots& out, int room);
// Its name, for the benchmark report: "x86-64-v4", "x86-64-v3", "x86-64-v2" or "portable".
const char* kernel_level();

}  // namespace swarmtrack::outline
