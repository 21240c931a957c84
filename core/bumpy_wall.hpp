#pragma once
// Frozen spheres laid as the paper's rough boundaries (SPEC section 3): bumpy bases and side
// walls.
#include <cstdint>

#include "core/particles.hpp"

namespace forceline::core {

// Bumpy walls: frozen spheres of diameter d in a close-packed triangular monolayer.
// A base in the plane z = top - d/2 (the reference plane is the spheres' tops, z = top),
// over the rectangle [x0, x1] x [y0, y1] (or a disk of radius `disk_radius` about the origin
// when > 0). In 2-D (planar) a close-packed row along x at y = 0.
// `wrap_y`: [y0, y1] is a whole period of a periodic y. The rows along y are then spaced to
// tile it (an even number of them, for the alternate rows' shift to match across the wrap)
// instead of stopping where the close-packed spacing runs out, which left a seam wider than
// a row, through which small grains fell (6 of 9310 in a 3-D bumpy silo).
void add_bumpy_base(Particles& p, double top, double x0, double x1, double y0, double y1,
                    double disk_radius, bool planar, std::int64_t& next_id, double d = 1.0,
                    std::int32_t type = 2, bool wrap_y = false);
// A bumpy side wall normal to x whose inner surface is the plane x = inner (spheres on the
// far side: centres at inner + side * d/2, side = +1 for a wall at the right), triangular in
// (y, z) over [y0, y1] x [z0, z1]; planar: a column along z at y = 0. `wrap_y` as for the
// base: the spheres along y spaced to tile the period.
void add_bumpy_side_wall(Particles& p, double inner, int side, double y0, double y1, double z0,
                         double z1, bool planar, std::int64_t& next_id, double d = 1.0,
                         std::int32_t type = 2, bool wrap_y = false);

}  // namespace forceline::core
