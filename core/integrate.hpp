#pragma once
// The integrator's loops (LAMMPS' fix nve/sphere), a header for the same reason as
// core/pair_rows.hpp: compiled with the default flags (kernel_generic) and for AVX-512
// (kernel_avx512, core/kernels_avx512.cpp), where 8 lanes of its divisions run at once.
#include <cstddef>
#include <cstdint>

#include "core/kernel_isa.hpp"
#include "core/particles.hpp"

#ifndef FORCELINE_KERNEL_NS
#define FORCELINE_KERNEL_NS kernel_generic
#endif

namespace forceline::core::FORCELINE_KERNEL_NS {

// The loops of fix nve/sphere over [b, e), as functions of restrict parameters (GCC honours
// restrict on parameters, not on local pointers), every operand loaded unconditionally and
// the frozen grains' exception (prescribed motion: v and omega kept) a select, so that GCC
// vectorises them; the values are those of the branching loop they replace.
// v += dt/2 F / m
inline void kick_linear(double* __restrict vx, double* __restrict vy, double* __restrict vz,
                        const double* __restrict fx, const double* __restrict fy,
                        const double* __restrict fz, const double* __restrict m,
                        const std::uint32_t* __restrict flags, std::size_t b, std::size_t e,
                        double dtf) {
  for (std::size_t i = b; i < e; ++i) {
    const bool frozen = flags[i] & kFrozen;
    const double ax = vx[i], ay = vy[i], az = vz[i], gx = fx[i], gy = fy[i], gz = fz[i];
    const double dtfm = dtf / m[i];
    vx[i] = frozen ? ax : ax + dtfm * gx;
    vy[i] = frozen ? ay : ay + dtfm * gy;
    vz[i] = frozen ? az : az + dtfm * gz;
  }
}
// omega += dt/2 T / (0.4 m R^2)
inline void kick_angular(double* __restrict wx, double* __restrict wy, double* __restrict wz,
                         const double* __restrict tx, const double* __restrict ty,
                         const double* __restrict tz, const double* __restrict m,
                         const double* __restrict r, const std::uint32_t* __restrict flags,
                         std::size_t b, std::size_t e, double dtfrotate) {
  for (std::size_t i = b; i < e; ++i) {
    const bool frozen = flags[i] & kFrozen;
    const double ax = wx[i], ay = wy[i], az = wz[i], gx = tx[i], gy = ty[i], gz = tz[i];
    const double dtirotate = dtfrotate / (r[i] * r[i] * m[i]);
    wx[i] = frozen ? ax : ax + dtirotate * gx;
    wy[i] = frozen ? ay : ay + dtirotate * gy;
    wz[i] = frozen ? az : az + dtirotate * gz;
  }
}
// x += dt v, frozen grains too (with their prescribed velocity)
inline void drift(double* __restrict x, double* __restrict y, double* __restrict z,
                  const double* __restrict vx, const double* __restrict vy,
                  const double* __restrict vz, std::size_t b, std::size_t e, double dtv) {
  for (std::size_t i = b; i < e; ++i) {
    x[i] += dtv * vx[i];
    y[i] += dtv * vy[i];
    z[i] += dtv * vz[i];
  }
}

// drift, and the rebuild test on the new positions: true when some particle is farther than
// sqrt(thr) from its reference (position at the last neighbour build), or NaN (!(d2 <= thr)),
// in one pass; no early exit, so that the loop vectorises (an or over the lanes)
inline bool drift_check(double* __restrict x, double* __restrict y, double* __restrict z,
                        const double* __restrict vx, const double* __restrict vy,
                        const double* __restrict vz, const double* __restrict rx,
                        const double* __restrict ry, const double* __restrict rz, std::size_t b,
                        std::size_t e, double dtv, double thr) {
  std::int64_t moved = 0;  // as wide as a double, and a select: SSE2 vectorises that too
  for (std::size_t i = b; i < e; ++i) {
    const double xi = x[i] + dtv * vx[i];
    const double yi = y[i] + dtv * vy[i];
    const double zi = z[i] + dtv * vz[i];
    x[i] = xi;
    y[i] = yi;
    z[i] = zi;
    const double dx = xi - rx[i], dy = yi - ry[i], dz = zi - rz[i];
    moved = dx * dx + dy * dy + dz * dz <= thr ? moved : std::int64_t{1};
  }
  return moved != 0;
}

inline IntegratorLoops integrator_loops() {
  return {&kick_linear, &kick_angular, &drift, &drift_check};
}

}  // namespace forceline::core::FORCELINE_KERNEL_NS
