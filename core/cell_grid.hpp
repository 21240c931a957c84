#pragma once
// Linked-cell grid built by a counting sort (count, exclusive scan, permute). After
// build(), `order` lists particle indices cell by cell; the simulation permutes particle
// data by it so that each cell's particles are contiguous ([start[c], start[c+1])).
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "core/box.hpp"

namespace forceline::core {

class CellGrid {
 public:
  // Cells are at least `min_cell` wide on every axis (the largest pair cutoff). On a
  // non-periodic axis particles outside the box are clamped into the edge cells, which
  // keeps every pair within the cutoff in adjacent cells.
  //
  // Cells are numbered with z slowest, then y, then x. For a force loop split among
  // `threads` row ranges, the slowest axis is instead the one whose cuts cross the fewest
  // cells (a periodic axis is cut twice: also where it wraps), so that fewer grains sit
  // next to another thread's range: the wide, low bed of a periodic box is cut vertically.
  void build(const Box& box, double min_cell, std::span<const double> x, std::span<const double> y,
             std::span<const double> z, int threads = 1);

  std::span<const std::int32_t> order() const { return order_; }
  std::span<const std::int32_t> start() const { return start_; }
  std::int32_t cell_of_sorted(std::size_t k) const { return cell_sorted_[k]; }
  const std::array<int, 3>& dims() const { return n_; }
  std::int64_t cell_count() const { return static_cast<std::int64_t>(n_[0]) * n_[1] * n_[2]; }
  std::int32_t flat(int ix, int iy, int iz) const {
    return ix * stride_[0] + iy * stride_[1] + iz * stride_[2];
  }
  // the cell's index along axis a
  int coordinate(std::int32_t cell, int a) const { return cell / stride_[a] % n_[a]; }
  // the axis that varies slowest along the cell order
  int slowest_axis() const { return slowest_; }

  // Unique neighbouring cell offsets along axis a: {-1,0,1}, or fewer where a periodic
  // axis has fewer than three cells (so no pair is found twice).
  const std::vector<int>& stencil(int a) const { return stencil_[a]; }
  bool periodic(int a) const { return periodic_[a]; }

 private:
  std::array<int, 3> n_{1, 1, 1};
  std::array<std::int32_t, 3> stride_{1, 1, 1};
  int slowest_ = 2;
  std::array<double, 3> lo_{}, inv_{};
  std::array<bool, 3> periodic_{};
  std::array<std::vector<int>, 3> stencil_;
  std::vector<std::int32_t> cell_;         // cell of particle i (input order)
  std::vector<std::int32_t> cell_sorted_;  // cell of the k-th particle in sorted order
  std::vector<std::int32_t> start_;        // exclusive scan of the counts, size cells + 1
  std::vector<std::int32_t> order_;        // sorted position -> input index
  std::vector<std::int32_t> fill_;         // scratch for the placement pass
};

}  // namespace forceline::core
