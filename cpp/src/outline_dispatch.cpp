// Picks the outline kernels compiled for the best instruction-set level the running CPU supports.
#include "swarmtrack/outline_kernels.hpp"
#include "swarmtrack/simd.hpp"

namespace swarmtrack::outline {
namespace {

struct Variant {
  void (*outline)(const Params&, const Frames&, Lanes&);
  void (*columns)(const Lanes&, const Columns&);
  int (*grid_lines)(const Lanes&, int, GridCursor&, const LineSlots&, int);
  const char* name;
};

Variant choose() {
#ifdef SWARMTRACK_OUTLINE_PER_LEVEL
  const int level = cpu_x86_level();
  if (level >= 4) return {isa_v4::outline, isa_v4::columns, isa_v4::grid_lines, "x86-64-v4"};
  if (level >= 3) return {isa_v3::outline, isa_v3::columns, isa_v3::grid_lines, "x86-64-v3"};
  return {isa_v2::outline, isa_v2::columns, isa_v2::grid_lines, "x86-64-v2"};
#else
  return {isa_portable::outline, isa_portable::columns, isa_portable::grid_lines, "portable"};
#endif
}

const Variant& chosen() {
  static const Variant v = choose();
  return v;
}

}  // namespace

void outline(const Params& p, const Frames& f, Lanes& lanes) { chosen().outline(p, f, lanes); }
void columns(const Lanes& lanes, const Columns& c) { chosen().columns(lanes, c); }
int grid_lines(const Lanes& lanes, int last, GridCursor& at, const LineSlots& out, int room) {
  return chosen().grid_lines(lanes, last, at, out, room);
}
const char* kernel_level() { return chosen().name; }

}  // namespace swarmtrack::outline
