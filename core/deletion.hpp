#pragma once
// Removal of grains that have left the experiment: off a raised disk, or out through the
// bottom of the box.
#include <cmath>
#include <cstddef>

#include "core/simulation.hpp"

namespace forceline::core {

// Deletion (SPEC section 3): mobile particles outside a vertical cylinder (r > radius about
// (cx, cy): grains falling off a raised disk) or below a height are removed.
struct DeletionRule {
  bool radial = false;
  double cx = 0, cy = 0, radius = 0;
  double z_below = -1e300;
  bool removes(double x, double y, double z) const {
    return (radial && std::hypot(x - cx, y - cy) > radius) || z < z_below;
  }
};
// Applies the rule; returns how many particles were removed.
std::size_t apply_deletion(Simulation& sim, const DeletionRule& rule);
// Removes the mobile particles below the box's lower z face when z is not periodic and
// gravity points down (-z): nothing brings them back (they fell past the base, e.g. through
// a gap between a bumpy disk and a silo wall), and a grain falling for ever would hold the
// static test open to max_time. Returns how many were removed.
std::size_t remove_fallen_below_box(Simulation& sim);

}  // namespace forceline::core
