#pragma once
// A block of touching particle pairs in structure-of-arrays form, and the contact law applied
// to all of them in one loop that the compiler vectorises (two lanes with the default x86-64
// flags, four or eight with -march=native). The force loop (Simulation::pair_rows) gathers
// the touching pairs of consecutive rows into a block, runs the law on the block, then
// scatters the forces in list order, so the sums, and therefore the results, are bitwise
// those of a loop that applies the law pair by pair.
#include <cstdint>

#include "core/contact_model.hpp"

namespace forceline::core {

// A particle's data as the force loop reads it for a partner, packed per particle and
// refreshed from the structure of arrays before each force evaluation: a partner is then
// one or two cache lines and a few vector loads, not 13 scalars from 13 arrays.
struct alignas(32) PackedPosition {
  double x, y, z, radius;
};
struct alignas(64) PackedMotion {
  double vx, vy, vz, wx, wy, wz, mass;
  double frozen;  // 1 for a frozen grain (m_eff is then the partner's mass), else 0
};

struct PairBlock {
  // 128 pairs x 30 arrays: 30 KiB, inside a 32 KiB L1 (case 1: 64 was 3-5 % slower per step,
  // 32 slower still, 256 no faster; docs/PERFORMANCE.md)
  static constexpr int kCapacity = 128;
  // where the pair is: list slot, row particle i, partner j
  alignas(64) std::int32_t k[kCapacity], i[kCapacity], j[kCapacity];
  // the law's inputs (ContactInput; R_i and R_j are also Hertz' a and b) and the history
  alignas(64) double dx[kCapacity], dy[kCapacity], dz[kCapacity], rsq[kCapacity];
  alignas(64) double radi[kCapacity], radj[kCapacity], radsum[kCapacity];
  alignas(64) double vr1[kCapacity], vr2[kCapacity], vr3[kCapacity];
  alignas(64) double ws1[kCapacity], ws2[kCapacity], ws3[kCapacity], meff[kCapacity];
  alignas(64) double s0[kCapacity], s1[kCapacity], s2[kCapacity];
  // its outputs (ContactOutput)
  alignas(64) double fx[kCapacity], fy[kCapacity], fz[kCapacity];
  alignas(64) double t1[kCapacity], t2[kCapacity], t3[kCapacity];
  alignas(64) double r[kCapacity], ccel[kCapacity];
  alignas(64) double fs1[kCapacity], fs2[kCapacity], fs3[kCapacity];
};

// One thread's block, on pages of its own. A block is written for every 128 touching pairs
// (some 800 times a step per thread on case 2). With two threads' blocks side by side in one
// allocation (the one's last lines on the same page as the other's first), the thread whose
// block came second ran its rows 20-33 % slower than alone at 2 threads on case 2, whichever
// CPU it ran on, and as fast as alone with its neighbour's block elsewhere (docs/
// PERFORMANCE.md, "Thread scaling"; how is not measured, no hardware counters there: the
// prefetchers, pulling in lines next to those touched, are the likely path). Page-aligned and
// a whole number of pages (32 KiB), a block shares no page with anything else.
struct alignas(4096) ThreadPairBlock {
  PairBlock block;
};
static_assert(sizeof(ThreadPairBlock) % 4096 == 0);

// The functions below are always_inline: core/kernels_avx512.cpp builds the force loop
// for AVX-512 and must hold no out-of-line copy of a function the generic code shares
// (tests/check_kernel_isolation.cmake).

// Pair u of the block as the law's input (friction mu).
[[gnu::always_inline]] inline ContactInput pair_input(const PairBlock& b, int u, double mu) {
  ContactInput c;
  c.delx = b.dx[u];
  c.dely = b.dy[u];
  c.delz = b.dz[u];
  c.rsq = b.rsq[u];
  c.radsum = b.radsum[u];
  c.hertz_a = b.radi[u];
  c.hertz_b = b.radj[u];
  c.hertz_den = b.radsum[u];
  c.vr1 = b.vr1[u];
  c.vr2 = b.vr2[u];
  c.vr3 = b.vr3[u];
  c.ws1 = b.ws1[u];
  c.ws2 = b.ws2[u];
  c.ws3 = b.ws3[u];
  c.meff = b.meff[u];
  c.mu = mu;
  return c;
}

// The contact law on pairs [0, m) of the block (particle-particle: friction p.mu).
template <ContactLaw Law, bool Update, bool Rescale>
[[gnu::always_inline]] inline void contact_block_fixed(const ContactParams& p, PairBlock& b, int m,
                                                       double dt) {
#pragma omp simd
  for (int u = 0; u < m; ++u) {
    const ContactInput c = pair_input(b, u, p.mu);
    const ContactOutput o =
        contact_force_fixed<Law, Update, Rescale>(p, c, b.s0[u], b.s1[u], b.s2[u], dt);
    b.fx[u] = o.fx;
    b.fy[u] = o.fy;
    b.fz[u] = o.fz;
    b.t1[u] = o.tor1;
    b.t2[u] = o.tor2;
    b.t3[u] = o.tor3;
    b.r[u] = o.r;
    b.ccel[u] = o.ccel;
    b.fs1[u] = o.fs1;
    b.fs2[u] = o.fs2;
    b.fs3[u] = o.fs3;
  }
}

template <ContactLaw Law>
[[gnu::always_inline]] inline void contact_block(const ContactParams& p, PairBlock& b, int m,
                                                 bool update_history, double dt) {
  if (!update_history)
    contact_block_fixed<Law, false, false>(p, b, m, dt);
  else if (p.rescale_history)
    contact_block_fixed<Law, true, true>(p, b, m, dt);
  else
    contact_block_fixed<Law, true, false>(p, b, m, dt);
}

}  // namespace forceline::core
