// Picks the kernels (cpp/kernels) compiled for the best instruction-set level the running CPU supports.
#include "swarmtrack/angle_kernels.hpp"
#include "swarmtrack/outline_kernels.hpp"
#include "swarmtrack/simd.hpp"

namespace swarmtrack {
namespace {

struct Variant {
  void (*outline)(const outline::Params&, const outline::Frames&, outline::Lanes&);
  void (*columns)(const outline::Lanes&, const outline::Columns&);
  int (*grid_lines)(const outline::Lanes&, int, outline::GridCursor&, const LineSlots&, int);
  outline::CameraListing (*list_camera)(const outline::Lanes&, int, bool, const LineSlots&);
  bool (*cos_sin)(const double*, double*, double*);
  const char* name;
};

#define SWARMTRACK_VARIANT(isa, name) \
  Variant { outline::isa::outline, outline::isa::columns, outline::isa::grid_lines, outline::isa::list_camera, angles::isa::cos_sin, name }

Variant choose() {
#ifdef SWARMTRACK_KERNELS_PER_LEVEL
  const int level = cpu_x86_level();
  if (level >= 4) return SWARMTRACK_VARIANT(isa_v4, "x86-64-v4");
  if (level >= 3) return SWARMTRACK_VARIANT(isa_v3, "x86-64-v3");
  return SWARMTRACK_VARIANT(isa_v2, "x86-64-v2");
#else
  return SWARMTRACK_VARIANT(isa_portable, "portable");
#endif
}
#undef SWARMTRACK_VARIANT

const Variant& chosen() {
  static const Variant v = choose();
  return v;
}

}  // namespace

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

namespace angles {
bool cos_sin(const double* angle, double* cosine, double* sine) { return chosen().cos_sin(angle, cosine, sine); }
}  // namespace angles

}  // namespace swarmtrack
