#pragma once
// The force loop over the rows of the half neighbour list (docs/PERFORMANCE.md: "What was
// optimised"): a header, so that the same source is compiled twice, once with the default
// flags (namespace kernel_generic, simulation_forces.cpp) and once for avx512 without FMA
// (namespace kernel_avx512, kernels_avx512.cpp); core/kernel_isa.hpp chooses at run time.
// Both give the same bits: every operation is an IEEE one on the same operands in the same
// order, only more lanes of it at once (no FMA, no reassociation).
#include <cstddef>
#include <cstdint>

#include "core/contact_record.hpp"
#include "core/kernel_isa.hpp"
#include "core/neighbor_list.hpp"  // imaged_separation

#ifndef FORCELINE_KERNEL_NS
#define FORCELINE_KERNEL_NS kernel_generic
#endif

namespace forceline::core::FORCELINE_KERNEL_NS {

// The contact of block slot u, as a state file records it (a recording evaluation only:
// the generic build; always_inline like every helper of the loop).
[[gnu::always_inline]] inline void record_pair_contact(const PairRowsView& v, const PairBlock& b,
                                                       int u, double mu) {
  const ContactInput c = pair_input(b, u, mu);
  ContactOutput o;
  o.r = b.r[u];
  o.ccel = b.ccel[u];
  o.fs1 = b.fs1[u];
  o.fs2 = b.fs2[u];
  o.fs3 = b.fs3[u];
  v.contacts[static_cast<std::size_t>(b.k[u])] = make_contact(b.i[u], b.j[u], -1, c, o);
}

// The forces and torques of particles below `split` go straight into the particle arrays
// (rows [begin, end) and their partners up to split belong to this thread alone); of those
// at or above it into `far`, six per particle from split on (another thread owns them).
//
// The rows in blocks of up to kCapacity touching pairs: (1) the separations of the listed
// pairs from (i, k) on, the touching ones appended to the block without a branch (the
// touching test is a coin flip in a packing listed with a skin; as a branch it mispredicts
// about half the time), the history of a pair that has just stopped touching zeroed (a
// rare, well-predicted branch on its live flag); (2) their velocities and masses; (3) the
// contact law on the whole block in one vectorised loop; (4) the forces scattered in list
// order, row i's own sum added when its last pair has been scattered: the additions of a
// pair-by-pair loop, in its order, so the result does not change.
//
// The row sums belong to row `open`; the rows between it and the next pair's row had no
// touching pair, so they are skipped rather than given +0 (a no-op on values that are never
// -0: the forces start at +0 and only pair sums are added, and x - x is +0), which on a
// sparse list (rain) would be a read and write of six arrays per particle for nothing.
template <ContactLaw Law, bool Record, bool Guard>
inline void pair_rows(const PairRowsView& v, std::size_t begin, std::size_t end, PairBlock& b,
                      std::size_t split, double* __restrict far, bool update_history,
                      double& max_ov_out) {
  double* __restrict fx = v.fx;
  double* __restrict fy = v.fy;
  double* __restrict fz = v.fz;
  double* __restrict tx = v.tx;
  double* __restrict ty = v.ty;
  double* __restrict tz = v.tz;
  // local copies: the force stores below cannot alias them, so they stay in registers
  const ContactParams cp = v.contact;
  const double dt = v.dt;
  const double L[3] = {v.length[0], v.length[1], v.length[2]};
  const PackedPosition* __restrict pos = v.pos;
  const PackedMotion* __restrict mot = v.mot;
  const std::int32_t* __restrict off = v.offsets;
  const std::int32_t* __restrict nj = v.j;
  std::uint8_t* __restrict live = v.live;
  const std::uint8_t* __restrict image = v.image;
  double* __restrict s0 = v.s0;
  double* __restrict s1 = v.s1;
  double* __restrict s2 = v.s2;
  double max_ov = max_ov_out;

  constexpr int C = PairBlock::kCapacity;
  std::size_t i = begin;
  std::int32_t k = begin < end ? off[begin] : 0;
  std::size_t open = begin;  // the row whose own sums are being accumulated
  double fxi = 0, fyi = 0, fzi = 0, txi = 0, tyi = 0, tzi = 0;
  const auto close_rows_before = [&](std::size_t row) {
    if (open < row) {
      fx[open] += fxi;
      fy[open] += fyi;
      fz[open] += fzi;
      tx[open] += txi;
      ty[open] += tyi;
      tz[open] += tzi;
      fxi = fyi = fzi = txi = tyi = tzi = 0;
      open = row;
    }
  };
  while (i < end) {
    int m = 0;
    while (i < end && m < C) {
      const PackedPosition pi = pos[i];
      const std::int32_t ke = off[i + 1];
      // (no std::min or std::max in this loop: an out-of-line copy of either would be a
      // symbol shared with the generic code, tests/check_kernel_isolation.cmake)
      const std::int32_t room = k + (C - m);
      for (const std::int32_t stop = ke < room ? ke : room; k < stop; ++k) {
        const std::int32_t j = nj[k];
        // the partner's motion record is read after the block fills (up to 128 touching
        // pairs later): asked for now, it has arrived by then. On a bed larger than the
        // caches (case 2) this is ~10 % of a step; a hint only, no value changes.
        __builtin_prefetch(&mot[j]);
        const PackedPosition pj = pos[j];
        double dx = pi.x - pj.x, dy = pi.y - pj.y, dz = pi.z - pj.z;
        if (const unsigned im = image[k]; im != 0) [[unlikely]] {  // across a periodic face
          dx = imaged_separation(pi.x, pj.x, L[0], im & 3u);
          dy = imaged_separation(pi.y, pj.y, L[1], (im >> 2) & 3u);
          dz = imaged_separation(pi.z, pj.z, L[2], im >> 4);
        }
        const double rsq = dx * dx + dy * dy + dz * dz;
        const double radsum = pi.radius + pj.radius;
        const bool touch = !(rsq >= radsum * radsum);
        b.k[m] = k;
        b.i[m] = static_cast<std::int32_t>(i);
        b.j[m] = j;
        b.dx[m] = dx;
        b.dy[m] = dy;
        b.dz[m] = dz;
        b.rsq[m] = rsq;
        b.radsum[m] = radsum;
        m += touch;
        if (live[k] > touch) s0[k] = s1[k] = s2[k] = 0.0;  // was live, no longer touching
        live[k] = touch;
      }
      if (k == ke) ++i;  // else the block is full in the middle of row i
    }
    for (int u = 0; u < m; ++u) {
      const auto ri = static_cast<std::size_t>(b.i[u]);
      const auto rj = static_cast<std::size_t>(b.j[u]);
      const auto kk = static_cast<std::size_t>(b.k[u]);
      const PackedMotion& qi = mot[ri];
      const PackedMotion& qj = mot[rj];
      const double radi = pos[ri].radius, radj = pos[rj].radius;
      b.radi[u] = radi;
      b.radj[u] = radj;
      b.vr1[u] = qi.vx - qj.vx;
      b.vr2[u] = qi.vy - qj.vy;
      b.vr3[u] = qi.vz - qj.vz;
      b.ws1[u] = radi * qi.wx + radj * qj.wx;
      b.ws2[u] = radi * qi.wy + radj * qj.wy;
      b.ws3[u] = radi * qi.wz + radj * qj.wz;
      const double mi = qi.mass, mj = qj.mass;
      double meff = mi * mj / (mi + mj);
      meff = qi.frozen != 0.0 ? mj : meff;
      meff = qj.frozen != 0.0 ? mi : meff;
      b.meff[u] = meff;
      b.s0[u] = s0[kk];
      b.s1[u] = s1[kk];
      b.s2[u] = s2[kk];
    }
    contact_block<Law>(cp, b, m, update_history, dt);
    for (int u = 0; u < m; ++u) {
      const auto ri = static_cast<std::size_t>(b.i[u]);
      const auto rj = static_cast<std::size_t>(b.j[u]);
      const auto kk = static_cast<std::size_t>(b.k[u]);
      close_rows_before(ri);
      s0[kk] = b.s0[u];
      s1[kk] = b.s1[u];
      s2[kk] = b.s2[u];
      const double radi = b.radi[u], radj = b.radj[u];
      fxi += b.fx[u];
      fyi += b.fy[u];
      fzi += b.fz[u];
      txi -= radi * b.t1[u];
      tyi -= radi * b.t2[u];
      tzi -= radi * b.t3[u];
      if (rj < split) {
        fx[rj] -= b.fx[u];
        fy[rj] -= b.fy[u];
        fz[rj] -= b.fz[u];
        tx[rj] -= radj * b.t1[u];
        ty[rj] -= radj * b.t2[u];
        tz[rj] -= radj * b.t3[u];
      } else {
        double* __restrict d = far + 6 * (rj - split);
        d[0] -= b.fx[u];
        d[1] -= b.fy[u];
        d[2] -= b.fz[u];
        d[3] -= radj * b.t1[u];
        d[4] -= radj * b.t2[u];
        d[5] -= radj * b.t3[u];
      }
      // the guard: one max per contact here; the pair is found only when it trips
      if constexpr (Guard) {  // std::max's (a < b ? b : a)
        const double ov = b.radsum[u] - b.r[u];
        max_ov = max_ov < ov ? ov : max_ov;
      }
      if constexpr (Record) record_pair_contact(v, b, u, cp.mu);
    }
  }
  close_rows_before(end);
  max_ov_out = max_ov;
}

}  // namespace forceline::core::FORCELINE_KERNEL_NS
