#include "core/neighbor_list.hpp"

#include <omp.h>
#include <algorithm>

#include "core/particles.hpp"

namespace forceline::core {

namespace {

// Collects the neighbours of rows [begin, end) into `js`, counts into `counts`.
void collect_rows(const CellGrid& grid, const NeighborInput& in, std::size_t begin, std::size_t end,
                  std::vector<std::int32_t>& js, std::int32_t* counts) {
  const auto& dims = grid.dims();
  const auto start = grid.start();
  const Box& box = *in.box;
  const double L[3] = {box.length(0), box.length(1), box.length(2)};
  const bool per[3] = {box.periodic[0], box.periodic[1], box.periodic[2]};
  js.clear();
  std::int32_t cell = -1;
  int ix = 0, iy = 0, iz = 0;
  for (std::size_t i = begin; i < end; ++i) {
    const std::int32_t c = grid.cell_of_sorted(i);
    if (c != cell) {  // rows come in cell order: the divisions once per cell, not per row
      cell = c;
      ix = grid.coordinate(c, 0);
      iy = grid.coordinate(c, 1);
      iz = grid.coordinate(c, 2);
    }
    const double xi = in.x[i], yi = in.y[i], zi = in.z[i], ri = in.radius[i];
    const bool frozen_i = in.flags[i] & kFrozen;
    const std::size_t before = js.size();
    for (int oz : grid.stencil(2)) {
      int cz = iz + oz;
      if (grid.periodic(2))
        cz = (cz + dims[2]) % dims[2];
      else if (cz < 0 || cz >= dims[2])
        continue;
      for (int oy : grid.stencil(1)) {
        int cy = iy + oy;
        if (grid.periodic(1))
          cy = (cy + dims[1]) % dims[1];
        else if (cy < 0 || cy >= dims[1])
          continue;
        for (int ox : grid.stencil(0)) {
          int cx = ix + ox;
          if (grid.periodic(0))
            cx = (cx + dims[0]) % dims[0];
          else if (cx < 0 || cx >= dims[0])
            continue;
          const auto cell = static_cast<std::size_t>(grid.flat(cx, cy, cz));
          const std::int32_t jb =
              std::max<std::int32_t>(start[cell], static_cast<std::int32_t>(i) + 1);
          const std::int32_t je = start[cell + 1];
          for (std::int32_t j = jb; j < je; ++j) {
            if (frozen_i && (in.flags[static_cast<std::size_t>(j)] & kFrozen)) continue;
            const auto uj = static_cast<std::size_t>(j);
            const double dx = separation(xi, in.x[uj], L[0], per[0]);
            const double dy = separation(yi, in.y[uj], L[1], per[1]);
            const double dz = separation(zi, in.z[uj], L[2], per[2]);
            const double cut = ri + in.radius[uj] + in.skin;
            if (dx * dx + dy * dy + dz * dz < cut * cut) js.push_back(j);
          }
        }
      }
    }
    // rows sorted by neighbour index: the order (and so the force sums) depend only on
    // the particle order, not on the stencil
    std::sort(js.begin() + static_cast<std::ptrdiff_t>(before), js.end());
    counts[i] = static_cast<std::int32_t>(js.size() - before);
  }
}

// Finds partner `oj` in row `oi` of the old list; returns the entry or -1.
inline std::int32_t find_in_row(const NeighborRows& old, std::int32_t oi, std::int32_t oj) {
  const auto row = static_cast<std::size_t>(oi);
  for (std::int32_t k = old.offsets[row]; k < old.offsets[row + 1]; ++k)
    if (old.j[static_cast<std::size_t>(k)] == oj) return k;
  return -1;
}

}  // namespace

void NeighborList::build(const CellGrid& grid, const NeighborInput& in,
                         std::span<const std::int32_t> prev_index, int threads) {
  std::swap(cur_, old_);
  const std::size_t n = in.x.size();
  threads = std::max(1, threads);
  if (static_cast<int>(thread_j_.size()) < threads)
    thread_j_.resize(static_cast<std::size_t>(threads));
  counts_.resize(n);

  // rows split evenly by count for the build itself
  auto chunk = [&](int t) {
    return std::pair<std::size_t, std::size_t>{n * t / threads, n * (t + 1) / threads};
  };
  if (threads == 1) {
    collect_rows(grid, in, 0, n, thread_j_[0], counts_.data());
  } else {
#pragma omp parallel num_threads(threads)
    {
      const int t = omp_get_thread_num();
      const auto [b, e] = chunk(t);
      collect_rows(grid, in, b, e, thread_j_[static_cast<std::size_t>(t)], counts_.data());
    }
  }
  cur_.offsets.resize(n + 1);
  cur_.offsets[0] = 0;
  for (std::size_t i = 0; i < n; ++i) cur_.offsets[i + 1] = cur_.offsets[i] + counts_[i];
  const auto npairs = static_cast<std::size_t>(cur_.offsets[n]);
  cur_.j.resize(npairs);
  cur_.s0.resize(npairs);
  cur_.s1.resize(npairs);
  cur_.s2.resize(npairs);
  for (int t = 0; t < threads; ++t) {
    const auto b = chunk(t).first;
    std::copy(thread_j_[static_cast<std::size_t>(t)].begin(),
              thread_j_[static_cast<std::size_t>(t)].end(), cur_.j.begin() + cur_.offsets[b]);
  }

  // carry the history of surviving pairs (copy, or negate if i and j swapped roles)
  const bool have_old = old_.rows() > 0 && !prev_index.empty();
  auto carry = [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const std::int32_t oi = have_old ? prev_index[i] : -1;
      for (std::int32_t k = cur_.offsets[i]; k < cur_.offsets[i + 1]; ++k) {
        const auto uk = static_cast<std::size_t>(k);
        double s[3] = {0, 0, 0};
        const std::int32_t oj = have_old ? prev_index[static_cast<std::size_t>(cur_.j[uk])] : -1;
        if (oi >= 0 && oj >= 0) {
          std::int32_t q = find_in_row(old_, oi, oj);
          double sign = 1.0;
          if (q < 0) {
            q = find_in_row(old_, oj, oi);
            sign = -1.0;
          }
          if (q >= 0) {
            const auto uq = static_cast<std::size_t>(q);
            s[0] = sign * old_.s0[uq];
            s[1] = sign * old_.s1[uq];
            s[2] = sign * old_.s2[uq];
          }
        }
        cur_.s0[uk] = s[0];
        cur_.s1[uk] = s[1];
        cur_.s2[uk] = s[2];
      }
    }
  };
  if (threads == 1) {
    carry(0, n);
  } else {
#pragma omp parallel num_threads(threads)
    {
      const auto [b, e] = chunk(omp_get_thread_num());
      carry(b, e);
    }
  }
  cur_.mark_live();
  cur_.mark_images(in);

  partition(threads);
}

NeighborRows::Defect NeighborRows::check() const {
  const auto str = [](auto v) { return std::to_string(v); };
  if (offsets.empty())
    return j.empty() ? Defect{} : Defect{"offsets", "missing while the pair list is not empty"};
  if (offsets.front() != 0 || static_cast<std::size_t>(offsets.back()) != j.size())
    return {"offsets", "the offsets do not span the pair list"};
  const std::size_t n = rows();
  for (std::size_t i = 0; i < n; ++i)
    if (offsets[i + 1] < offsets[i]) return {"offsets", "the offsets decrease at row " + str(i)};
  if (s0.size() != j.size() || s1.size() != j.size() || s2.size() != j.size())
    return {"s0", "shear history and pair list of different lengths"};
  // the offsets span j and do not decrease, so the rows cover every pair once
  for (std::size_t i = 0; i < n; ++i)
    for (auto k = static_cast<std::size_t>(offsets[i]);
         k < static_cast<std::size_t>(offsets[i + 1]); ++k) {
      if (j[k] < 0 || static_cast<std::size_t>(j[k]) >= n)
        return {"j", "pair " + str(k) + " refers to row " + str(j[k]) + " of " + str(n)};
      if (static_cast<std::size_t>(j[k]) <= i)
        return {"j", "pair " + str(k) + " of row " + str(i) + " refers to row " + str(j[k]) +
                         ", not to one after it (a half list)"};
    }
  return {};
}

void NeighborRows::mark_images(const NeighborInput& in) {
  image.resize(pairs());
  for (std::size_t i = 0; i < rows(); ++i)
    for (auto k = static_cast<std::size_t>(offsets[i]);
         k < static_cast<std::size_t>(offsets[i + 1]); ++k) {
      const auto uj = static_cast<std::size_t>(j[k]);
      image[k] = image_code(*in.box, in.x[i], in.y[i], in.z[i], in.x[uj], in.y[uj], in.z[uj]);
    }
}

void NeighborList::restore(NeighborRows rows, int threads, const NeighborInput& in, bool stale) {
  cur_ = std::move(rows);
  cur_.mark_live();  // a checkpoint holds the history, not the flags or the images
  if (stale)
    cur_.image.assign(cur_.pairs(), 0);
  else
    cur_.mark_images(in);
  old_ = NeighborRows{};
  partition(std::max(1, threads));
}

void NeighborList::partition(int threads) {
  // balanced partition by pairs for the force loop
  const std::size_t n = cur_.rows();
  const std::size_t npairs = cur_.pairs();
  partition_.assign(static_cast<std::size_t>(threads) + 1, 0);
  std::size_t row = 0;
  for (int t = 1; t < threads; ++t) {
    const auto target = static_cast<std::int32_t>(npairs * static_cast<std::size_t>(t) /
                                                  static_cast<std::size_t>(threads));
    while (row < n && cur_.offsets[row] < target) ++row;
    partition_[static_cast<std::size_t>(t)] = static_cast<std::int32_t>(row);
  }
  partition_[static_cast<std::size_t>(threads)] = static_cast<std::int32_t>(n);
  // how far past its own rows each thread's partners reach (every pair looked at, not only
  // the rows' last: rows restored from a checkpoint are not trusted to be sorted)
  reach_.assign(static_cast<std::size_t>(threads), 0);
  gap_.assign(static_cast<std::size_t>(threads), {0, 0});
  for (int t = 0; t < threads; ++t) {
    const auto lo = static_cast<std::size_t>(partition_[static_cast<std::size_t>(t)]);
    const auto hi = static_cast<std::size_t>(partition_[static_cast<std::size_t>(t) + 1]);
    const auto end = static_cast<std::int32_t>(hi);
    far_.clear();
    if (hi > lo)
      for (std::int32_t k = cur_.offsets[lo]; k < cur_.offsets[hi]; ++k)
        if (cur_.j[k] >= end) far_.push_back(cur_.j[k]);
    std::sort(far_.begin(), far_.end());
    reach_[static_cast<std::size_t>(t)] = far_.empty() ? end : far_.back() + 1;
    std::pair<std::int32_t, std::int32_t> widest{end, end};
    for (std::size_t q = 1; q < far_.size(); ++q)
      if (far_[q] - far_[q - 1] - 1 > widest.second - widest.first)
        widest = {far_[q - 1] + 1, far_[q]};
    gap_[static_cast<std::size_t>(t)] = widest;
  }
}

}  // namespace forceline::core
