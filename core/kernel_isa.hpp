#pragma once
// The hot loops, the pair force loop (core/pair_rows.hpp) and the integrator's
// (core/integrate.hpp), are compiled twice: with the default x86-64 flags, and, in the
// default build on x86-64, a second time for AVX-512 (F, CD, BW, DQ, VL) without FMA,
// chosen at run time where the CPU has it. Both builds do the same IEEE operations on the
// same operands in the same order, so they give the same bits (tested:
// tests/core/test_kernel_isa.cpp); the second runs the block's contact law on 8 lanes
// instead of 2, replaces SSE2's select sequences by masked blends and divides 8 at once
// (docs/PERFORMANCE.md).
#include <cstddef>
#include <cstdint>

#include "core/contact_model.hpp"
#include "core/contact_record.hpp"
#include "core/pair_block.hpp"

namespace forceline::core {

enum class KernelIsa { automatic, generic, avx512 };

// The arrays the force loop reads and writes (one Simulation's, for one force evaluation).
struct PairRowsView {
  double *fx, *fy, *fz, *tx, *ty, *tz;
  ContactParams contact;
  double dt;
  double length[3];  // box lengths (periodic images)
  const PackedPosition* pos;
  const PackedMotion* mot;
  const std::int32_t* offsets;  // the half list's rows and partners
  const std::int32_t* j;
  std::uint8_t* live;
  const std::uint8_t* image;
  double *s0, *s1, *s2;  // shear history per listed pair
  Contact* contacts;     // the recorded network, one slot per listed pair (Record only)
};

// True where this build has the avx512 loop and the CPU runs it.
bool avx512_kernels_available();
// The kernel a request means here: automatic -> FORCELINE_KERNEL from the environment if
// set ("generic", "avx512" or "auto"), else avx512 where available, else generic.
// Throws std::invalid_argument for a kernel this build or CPU cannot run, or an unknown
// FORCELINE_KERNEL value.
KernelIsa resolve_kernel_isa(KernelIsa requested);
const char* kernel_isa_name(KernelIsa k);

// The integrator's loops (core/integrate.hpp), one build's.
struct IntegratorLoops {
  // v += dtf F / m, frozen grains excepted
  void (*kick_linear)(double* vx, double* vy, double* vz, const double* fx, const double* fy,
                      const double* fz, const double* m, const std::uint32_t* flags, std::size_t b,
                      std::size_t e, double dtf);
  // omega += dtfrotate T / (m R^2), frozen grains excepted
  void (*kick_angular)(double* wx, double* wy, double* wz, const double* tx, const double* ty,
                       const double* tz, const double* m, const double* r,
                       const std::uint32_t* flags, std::size_t b, std::size_t e, double dtfrotate);
  // x += dtv v
  void (*drift)(double* x, double* y, double* z, const double* vx, const double* vy,
                const double* vz, std::size_t b, std::size_t e, double dtv);
  // the same, and whether any new position lies farther than sqrt(thr) from (rx, ry, rz)
  // or is not finite (the neighbour list's rebuild test, in the same pass)
  bool (*drift_check)(double* x, double* y, double* z, const double* vx, const double* vy,
                      const double* vz, const double* rx, const double* ry, const double* rz,
                      std::size_t b, std::size_t e, double dtv, double thr);
};

namespace avx512 {
// core/integrate.hpp's loops built for AVX-512.
IntegratorLoops integrator_loops();

// core/pair_rows.hpp's loop, built for avx512 (no contact recording: that evaluation is
// rare and runs the generic loop). Call only where avx512_kernels_available().
template <ContactLaw Law, bool Guard>
void pair_rows(const PairRowsView& v, std::size_t begin, std::size_t end, PairBlock& b,
               std::size_t split, double* far, bool update_history, double& max_ov);
}  // namespace avx512

}  // namespace forceline::core
