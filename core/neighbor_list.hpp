#pragma once
// Verlet half neighbour list with a skin, in compressed rows, and the per-pair contact
// history (shear displacement) stored flat beside it. A pair (i, j) is listed once, in the
// row of the smaller index, when |r_ij| < R_i + R_j + skin (a polydisperse-aware cutoff);
// frozen-frozen pairs are never listed. The history is carried across rebuilds and
// reorders through the particles' previous indices (a permutation, so ids stay stable).
#include <bit>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/box.hpp"
#include "core/cell_grid.hpp"

namespace forceline::core {

struct NeighborRows {
  std::vector<std::int32_t> offsets;  // row i is [offsets[i], offsets[i+1])
  std::vector<std::int32_t> j;
  std::vector<double> s0, s1, s2;  // shear history of each listed pair
  // live[k] == 0 means the history of pair k is exactly +0.0: the force loop then has
  // nothing to zero when the pair is not touching (one byte instead of three doubles read
  // and written per listed pair and step). Whoever writes s0..s2 other than the force loop
  // calls mark_live().
  std::vector<std::uint8_t> live;
  // The periodic image of j that pair k uses, fixed at the build: per axis a, bits 2a, 2a+1
  // hold 1 (j + L_a), 2 (j - L_a) or 0 (j itself), the choice separation() makes. A particle
  // moves at most half the skin before the next build, so the nearest image of a pair that
  // can touch does not change in between (a period is longer than twice the cutoff); the
  // force loop then skips the per-axis tests (imaged_separation).
  std::vector<std::uint8_t> image;

  // image[k] for every pair, from the positions (after a build, and on restore).
  void mark_images(const struct NeighborInput& in);

  // live[k] = (history of k is not +0.0 in all three components), for every pair; -0.0
  // counts as live (a carried history negated), so that the loop turns it into +0.0 as it
  // did before the flags existed: the bits of every result stay those of a plain loop.
  void mark_live() {
    live.resize(j.size());
    const auto bits = [](double v) { return std::bit_cast<std::uint64_t>(v); };
    for (std::size_t k = 0; k < j.size(); ++k)
      live[k] = (bits(s0[k]) | bits(s1[k]) | bits(s2[k])) != 0;
  }

  std::size_t rows() const { return offsets.empty() ? 0 : offsets.size() - 1; }
  std::size_t pairs() const { return j.size(); }

  // What the force loop and the threads' ownership of the forces rely on, checked on rows
  // from outside (a checkpoint): offsets that span the pairs and do not decrease, one shear
  // history per pair, every partner inside the list and after its row (a half list; a
  // grain paired with itself would divide by a zero distance). The first problem found, or
  // an empty message; `dataset` names the array at fault ("offsets", "j" or "s0").
  struct Defect {
    const char* dataset = "";
    std::string message;
    explicit operator bool() const { return !message.empty(); }
  };
  Defect check() const;
};

struct NeighborInput {
  const Box* box;
  std::span<const double> x, y, z, radius;
  std::span<const std::uint32_t> flags;
  double skin;
};

class NeighborList {
 public:
  // Rebuilds from a grid whose sorted order the particle arrays already follow.
  // prev_index[i] is particle i's index at the previous build (-1 if new); the history of
  // every pair that existed then is copied over (negated when the pair's orientation flips).
  void build(const CellGrid& grid, const NeighborInput& in,
             std::span<const std::int32_t> prev_index, int threads);

  NeighborRows& rows() { return cur_; }
  const NeighborRows& rows() const { return cur_; }

  // Installs rows saved in a checkpoint (and recomputes the thread partition and, from the
  // positions, the images). `stale`: the rows are those of the particles before grains were
  // added or removed, kept only for the rebuild due next, which reads their pairs and shear
  // history and nothing else; their indices do not refer to the current positions, so no
  // images are computed from them.
  void restore(NeighborRows rows, int threads, const NeighborInput& in, bool stale = false);

  // Row ranges with about equal numbers of pairs, one per thread (deterministic).
  std::span<const std::int32_t> row_partition() const { return partition_; }
  // One past the largest partner index of each thread's rows (at least the part's end): a
  // thread's force writes beyond its own rows fall in [row_partition()[t + 1], reach[t]).
  std::span<const std::int32_t> partition_reach() const { return reach_; }
  // The widest stretch [lo, hi) between two of the partners that thread t's rows have past
  // their range (lo == hi if none): its rows write nothing there. A range cut twice on a
  // periodic axis has partners just past its end and at the far end, across the wrap.
  std::pair<std::int32_t, std::int32_t> partition_gap(std::size_t t) const { return gap_[t]; }

 private:
  NeighborRows cur_, old_;
  std::vector<std::vector<std::int32_t>> thread_j_;
  std::vector<std::int32_t> counts_;
  std::vector<std::int32_t> partition_;
  std::vector<std::int32_t> reach_;
  std::vector<std::pair<std::int32_t, std::int32_t>> gap_;
  std::vector<std::int32_t> far_;  // scratch: the partners beyond a thread's rows
  void partition(int threads);
};

// Nearest-image separation on periodic axes: the partner's image is shifted by a period
// (as LAMMPS' ghost atoms are), then subtracted.
inline double separation(double xi, double xj, double L, bool periodic) {
  if (periodic) {
    const double d = xi - xj;
    if (d > 0.5 * L) return xi - (xj + L);
    if (d < -0.5 * L) return xi - (xj - L);
    return d;
  }
  return xi - xj;
}

// The image code (NeighborRows::image) of one pair: the periods separation() adds to j.
inline std::uint8_t image_code(const Box& b, double xi, double yi, double zi, double xj, double yj,
                               double zj) {
  const double d[3] = {xi - xj, yi - yj, zi - zj};
  unsigned code = 0;
  for (int a = 0; a < 3; ++a) {
    if (!b.periodic[a]) continue;
    const double L = b.length(a);
    if (d[a] > 0.5 * L)
      code |= 1u << (2 * a);
    else if (d[a] < -0.5 * L)
      code |= 2u << (2 * a);
  }
  return static_cast<std::uint8_t>(code);
}

// xi - xj with j's image `code` (0, 1, 2 of one axis): the bits of separation().
// (always_inline: core/kernels_avx512.cpp must hold no out-of-line copy of it.)
[[gnu::always_inline]] inline double imaged_separation(double xi, double xj, double L,
                                                       unsigned code) {
  if (code == 1) return xi - (xj + L);
  if (code == 2) return xi - (xj - L);
  return xi - xj;
}

// r_i - r_j (nearest image on periodic axes) and its square, as the force loop computes them,
// so that a contact rebuilt from positions has bitwise the normal the kernel used.
struct PairSeparation {
  double dx, dy, dz, rsq;
};
inline PairSeparation pair_separation(const Box& b, double xi, double yi, double zi, double xj,
                                      double yj, double zj) {
  PairSeparation s;
  s.dx = separation(xi, xj, b.length(0), b.periodic[0]);
  s.dy = separation(yi, yj, b.length(1), b.periodic[1]);
  s.dz = separation(zi, zj, b.length(2), b.periodic[2]);
  s.rsq = s.dx * s.dx + s.dy * s.dy + s.dz * s.dz;
  return s;
}

}  // namespace forceline::core
