// The vectorised part of the likelihood: for every limb of up to four cameras at once, the contour points
// of its cone, its two edge sample lines and the size of its silhouette grid; then the grid's columns.
//
// Data are laid out one lane per (camera, limb) (structure of arrays) and the loops have no branches, so
// the compiler vectorises them over lanes: 4 cameras x 10 limbs = 40 lanes, computed with AVX-512 as two
// vectors of 16 floats and one of 8 (not three of 16: an eighth less work). Single precision: these
// loops are bound by the divider and the square root, which take about half as long per vector in
// float as in double, and a vector holds twice the lanes. Contour points come
// out at most about 1e-4 pixel from double precision (a thousandth of a sample step; tested), and the
// NumPy reference does the same float32 operations in the same order.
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
constexpr int kLaneGroup = 8;        // lanes computed are rounded up to a multiple of this (a vector of 8)
constexpr int kLaneSlots = (kLanes + 15) / 16 * 16;  // array size: 48, whole vectors of 16

// Per lane: its camera and its limb. Lanes from `lanes` on are not computed; lanes below it that no
// camera uses must hold finite values (zeros will do).
struct Params {
  float fx[kLaneSlots], fy[kLaneSlots], cx[kLaneSlots], cy[kLaneSlots], alpha[kLaneSlots];
  float k1[kLaneSlots], k2[kLaneSlots], p1[kLaneSlots], p2[kLaneSlots], k3[kLaneSlots];
  float R[9][kLaneSlots], T[3][kLaneSlots];  // cam_from_world, R row-major
  float max_r2[kLaneSlots];              // the lens model is trusted for x^2 + y^2 up to this
  float width[kLaneSlots], height[kLaneSlots];  // image size, pixels
  float inv_edge_step[kLaneSlots], inv_grid_step[kLaneSlots];  // 1 / sampling step in pixels
  float cap[kLaneSlots];                 // most samples on one line
  // The limb's cone length along its z, and the semi-axes (x, y) of its bottom and top end ellipses.
  float length[kLaneSlots], a0[kLaneSlots], b0[kLaneSlots], a1[kLaneSlots], b1[kLaneSlots];
  int lanes;                          // lanes in use, a multiple of kLaneGroup
};

// In: each lane's limb frame in world coordinates (world_from_limb: R row-major, t), one pose.
struct Frames {
  float R[9][kLaneSlots], t[3][kLaneSlots];
};

struct Lanes {
  // Out: contour pixels [end: 0 bottom, 1 top][side], axis depths at the ends, usable (1) or not (0).
  float u[2][2][kLaneSlots], v[2][2][kLaneSlots], depth[2][kLaneSlots], ok[kLaneSlots];
  // Out: per side, the edge line from the bottom to the top contour point: sample count, 16.16 fixed
  // start and step (integral floats), and whether both ends lie inside the image (1) or not (0).
  float edge_n[2][kLaneSlots], edge_u0[2][kLaneSlots], edge_v0[2][kLaneSlots], edge_du[2][kLaneSlots], edge_dv[2][kLaneSlots];
  float edge_inside[2][kLaneSlots];
  // Out: silhouette grid: samples along the limb (na) and columns across it (nw), all corners inside.
  float grid_na[kLaneSlots], grid_nw[kLaneSlots], grid_inv_na[kLaneSlots], grid_inv_nw[kLaneSlots], grid_inside[kLaneSlots];
};

// Columns of the silhouette grids: column c is column j[c] of limb limb[c]; out: 16.16 start and step.
struct Columns {
  int count = 0;
  const std::int32_t* limb = nullptr;
  const std::int32_t* j = nullptr;
  float *u0 = nullptr, *v0 = nullptr, *du = nullptr, *dv = nullptr;
};

// Where grid_lines goes on: a lane and a column of its grid.
struct GridCursor {
  int lane = 0, j = 0;
};

constexpr int kListingRoom = 32;  // entries list_camera may write per field
// What list_camera found in one camera's lanes base .. base + kLimbLanes - 1; bit l of a mask is lane base + l.
struct CameraListing {
  int edge_lines = 0;     // edge lines written (usable lanes, both ends inside the image)
  int edge_samples = 0;   // samples on both edge lines of every usable lane, inside or not
  int sil_samples = 0;    // grid samples (na * nw) of every usable lane
  std::uint32_t unusable = 0;          // not ok
  std::uint32_t edge_outside[2] = {};  // usable, the side's line leaves the image
  std::uint32_t grid_inside = 0, grid_outside = 0;  // usable, the grid lies inside / crosses the border
};

#define SWARMTRACK_OUTLINE_KERNELS(isa)                                                      \
  namespace isa {                                                                            \
  void outline(const Params& p, const Frames& frames, Lanes& lanes);                         \
  void columns(const Lanes& lanes, const Columns& columns);                                  \
  int grid_lines(const Lanes& lanes, int last, GridCursor& at, const LineSlots& out, int room); \
  CameraListing list_camera(const Lanes& lanes, int base, bool edges, const LineSlots& out); \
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
// from column at.j of lane at.lane on, in order, as many as fit in room; at moves past them. Returns how many were written. One call per camera and map
// pass instead of a call per column: most grids have only 2-4 columns.
int grid_lines(const Lanes& lanes, int last, GridCursor& at, const LineSlots& out, int room);
// One camera's edge lines that lie inside the image, at out (room for kListingRoom entries: the vector
// variant writes two whole vectors per field), limb by limb, side 0 then side 1 (a limb's two lines run side by
// side, so listed together they share cache lines; none when edges is false), and its counts.
CameraListing list_camera(const Lanes& lanes, int base, bool edges, const LineSlots& out);
// Its name, for the benchmark report: "x86-64-v4", "x86-64-v3", "x86-64-v2" or "portable".
const char* kernel_level();

}  // namespace swarmtrack::outline
