#pragma once
// One contact of the network as the force loops record it.
#include <cstdint>

#include "core/contact_model.hpp"

namespace forceline::core {

// One contact of the network at the last force evaluation that recorded it. For a wall
// contact j_index is -1 and wall the wall's index; the normal n points from j (or the wall's
// contact point) to i; forces act on i.
struct Contact {
  std::int32_t i = 0, j = -1, wall = -1;
  double nx = 0, ny = 0, nz = 0;
  double fnx = 0, fny = 0, fnz = 0;  // normal force on i
  double ftx = 0, fty = 0, ftz = 0;  // tangential force on i
  double overlap = 0;
};

// One recorded contact from the kernel's input and output (pairs and walls alike).
inline Contact make_contact(std::int32_t i, std::int32_t j, std::int32_t wall,
                            const ContactInput& c, const ContactOutput& o) {
  Contact k{i, j, wall};
  k.nx = c.delx / o.r;
  k.ny = c.dely / o.r;
  k.nz = c.delz / o.r;
  k.fnx = c.delx * o.ccel;
  k.fny = c.dely * o.ccel;
  k.fnz = c.delz * o.ccel;
  k.ftx = o.fs1;
  k.fty = o.fs2;
  k.ftz = o.fs3;
  k.overlap = c.radsum - o.r;
  return k;
}

}  // namespace forceline::core
