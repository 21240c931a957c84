#include "core/depositor.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace forceline::core {

bool Depositor::region_occupied(const Simulation& sim) const {
  const Particles& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!(p.flags[i] & kFrozen) && spec_.region.contains_centre(p.x[i], p.y[i], p.z[i]))
      return true;
  return false;
}

void Depositor::update_release(Simulation& sim) const {
  Particles& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.release_time[i] < 0 && !spec_.region.contains_centre(p.x[i], p.y[i], p.z[i]))
      p.release_time[i] = sim.time();
}

std::size_t Depositor::step(Simulation& sim) {
  if (done() || region_occupied(sim)) return 0;
  return fill(sim);
}

std::size_t Depositor::fill(Simulation& sim) {
  Particles& p = sim.particles();
  const Box& box = sim.config().box;
  const Region& reg = spec_.region;
  const double dmax = spec_.d_max;

  // hash grid of cell dmax over the region's bounding box grown by dmax; a periodic axis
  // is hashed over the whole period with wrapped cells and nearest-image distances
  double lo[3], hi[3];
  if (reg.shape == RegionShape::cuboid) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = reg.lo[static_cast<std::size_t>(a)] - dmax;
      hi[a] = reg.hi[static_cast<std::size_t>(a)] + dmax;
    }
  } else {
    lo[0] = reg.cx - reg.r_out - dmax;
    hi[0] = reg.cx + reg.r_out + dmax;
    lo[1] = reg.cy - reg.r_out - dmax;
    hi[1] = reg.cy + reg.r_out + dmax;
    lo[2] = reg.lo[2] - dmax;
    hi[2] = reg.hi[2] + dmax;
  }
  bool wrap[3];
  int n[3];
  double L[3];
  for (int a = 0; a < 3; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    wrap[a] = box.periodic[ua];
    if (wrap[a]) {
      lo[a] = box.lo[ua];
      hi[a] = box.hi[ua];
    }
    L[a] = box.length(a);
    n[a] = std::max(1, static_cast<int>((hi[a] - lo[a]) / dmax));
    n[a] = std::min(n[a], 2048);
  }
  const auto ncell = static_cast<std::size_t>(n[0]) * static_cast<std::size_t>(n[1]) *
                     static_cast<std::size_t>(n[2]);
  hash_head_.assign(ncell, -1);
  hash_next_.clear();
  std::vector<std::size_t> members;  // particle indices in the hash, by hash slot
  auto cell_index = [&](int a, double v) {
    int k = static_cast<int>(std::floor((v - lo[a]) / (hi[a] - lo[a]) * n[a]));
    if (wrap[a]) return ((k % n[a]) + n[a]) % n[a];
    return std::clamp(k, 0, n[a] - 1);
  };
  auto flat = [&](int ix, int iy, int iz) {
    return (static_cast<std::size_t>(iz) * static_cast<std::size_t>(n[1]) +
            static_cast<std::size_t>(iy)) *
               static_cast<std::size_t>(n[0]) +
           static_cast<std::size_t>(ix);
  };
  auto insert = [&](std::size_t i) {
    const std::size_t c = flat(cell_index(0, p.x[i]), cell_index(1, p.y[i]), cell_index(2, p.z[i]));
    hash_next_.push_back(hash_head_[c]);
    members.push_back(i);
    hash_head_[c] = static_cast<std::int64_t>(members.size() - 1);
  };
  auto in_bbox = [&](std::size_t i) {
    const double q[3] = {p.x[i], p.y[i], p.z[i]};
    for (int a = 0; a < 3; ++a)
      if (!wrap[a] && (q[a] < lo[a] - dmax || q[a] > hi[a] + dmax)) return false;
    return true;
  };
  for (std::size_t i = 0; i < p.size(); ++i)
    if (in_bbox(i)) insert(i);

  auto overlaps = [&](double x, double y, double z, double r) {
    const double q[3] = {x, y, z};
    int c[3];
    for (int a = 0; a < 3; ++a) c[a] = cell_index(a, q[a]);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          int k[3] = {c[0] + dx, c[1] + dy, c[2] + dz};
          bool skip = false;
          for (int a = 0; a < 3; ++a) {
            if (wrap[a])
              k[a] = ((k[a] % n[a]) + n[a]) % n[a];
            else if (k[a] < 0 || k[a] >= n[a])
              skip = true;
          }
          if (skip) continue;
          for (std::int64_t h = hash_head_[flat(k[0], k[1], k[2])]; h >= 0;
               h = hash_next_[static_cast<std::size_t>(h)]) {
            const std::size_t j = members[static_cast<std::size_t>(h)];
            const double ex = separation(x, p.x[j], L[0], wrap[0]);
            const double ey = separation(y, p.y[j], L[1], wrap[1]);
            const double ez = separation(z, p.z[j], L[2], wrap[2]);
            const double s = r + p.radius[j];
            if (ex * ex + ey * ey + ez * ez < s * s) return true;
          }
        }
    return false;
  };

  // target: placed volume (2-D: disk area over the region's x-z area) = fraction x region
  const double thickness = spec_.planar ? reg.hi[1] - reg.lo[1] : 1.0;
  const double target = spec_.solid_fraction * reg.volume() / thickness;
  std::uniform_real_distribution<double> diam(spec_.d_min, spec_.d_max);
  double placed = 0;
  std::size_t added = 0;
  int failures = 0;
  while (placed < target && inserted_ < spec_.count && failures < spec_.attempts_per_particle) {
    const double d = diam(rng_);
    const double r = 0.5 * d;
    const auto c = reg.sample(rng_, r, spec_.planar);
    if (overlaps(c[0], c[1], c[2], r)) {
      ++failures;
      continue;
    }
    failures = 0;
    const std::uint32_t fl = spec_.planar ? kPlanar : 0u;
    const std::size_t i = p.add(next_id_++, c[0], c[1], c[2], r, d * d * d, spec_.type, fl);
    p.release_time[i] = -1.0;  // still inside the deposition region
    insert(i);
    placed += spec_.planar ? M_PI * r * r : M_PI / 6 * d * d * d;
    ++inserted_;
    ++added;
  }
  if (added > 0) {
    sim.particles_added();
    ++fills_;
    last_time_ = sim.time();
  }
  last_fraction_ = placed * thickness / reg.volume();
  return added;
}

std::string Depositor::rng_state() const {
  std::ostringstream s;
  s << rng_;
  return s.str();
}

void Depositor::restore(std::int64_t inserted, std::int64_t fills, std::int64_t next_id,
                        double last_time, const std::string& rng_state) {
  inserted_ = inserted;
  fills_ = fills;
  next_id_ = next_id;
  last_time_ = last_time;
  std::istringstream s(rng_state);
  s >> rng_;
}

}  // namespace forceline::core
