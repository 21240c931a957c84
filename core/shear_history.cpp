#include "core/shear_history.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <string>

namespace forceline::core {

ShearRestore restore_shear_history(Simulation& sim, const Particles& particles,
                                   const std::vector<Contact>& contacts) {
  const Particles& p = sim.particles();
  NeighborRows& rows = sim.neighbor_list().rows();
  if (rows.rows() != p.size())
    throw std::logic_error("restore_shear_history: call Simulation::setup() first");
  // simulation index of every id (sorted ids, binary search)
  std::vector<std::size_t> by_id(p.size());
  std::iota(by_id.begin(), by_id.end(), 0);
  std::sort(by_id.begin(), by_id.end(), [&](auto a, auto b) { return p.id[a] < p.id[b]; });
  auto index_of = [&](std::int64_t id) -> long {
    const auto it = std::lower_bound(by_id.begin(), by_id.end(), id,
                                     [&](std::size_t k, std::int64_t v) { return p.id[k] < v; });
    return it != by_id.end() && p.id[*it] == id ? static_cast<long>(*it) : -1;
  };
  const ContactParams& cp = sim.config().contact;
  auto& wall_hist = sim.wall_history();
  ShearRestore r;
  for (const Contact& c : contacts) {
    const long u = index_of(particles.id[static_cast<std::size_t>(c.i)]);
    if (u < 0) {
      ++r.missing;
      continue;
    }
    const auto iu = static_cast<std::size_t>(u);
    const double ft[3] = {c.ftx, c.fty, c.ftz};
    double s[3];
    if (c.j < 0) {
      if (c.wall < 0 || static_cast<std::size_t>(c.wall) >= wall_hist.size()) {
        ++r.missing;
        continue;
      }
      // a wall is an infinite partner: R_eff = R_i
      shear_from_tangential_force(cp, c.overlap, p.radius[iu], ft, s);
      auto& h = wall_hist[static_cast<std::size_t>(c.wall)];
      h.s0[iu] = s[0];
      h.s1[iu] = s[1];
      h.s2[iu] = s[2];
      ++r.walls;
      continue;
    }
    const long v = index_of(particles.id[static_cast<std::size_t>(c.j)]);
    if (v < 0) {
      ++r.missing;
      continue;
    }
    // the pair sits in the row of the smaller index; the history there belongs to the row's
    // particle, whose tangential force is ft when it is c.i and -ft otherwise
    const auto row = static_cast<std::size_t>(std::min(u, v));
    const auto partner = static_cast<std::int32_t>(std::max(u, v));
    const auto b = static_cast<std::size_t>(rows.offsets[row]);
    const auto e = static_cast<std::size_t>(rows.offsets[row + 1]);
    std::size_t k = b;
    while (k < e && rows.j[k] != partner) ++k;
    if (k == e) {
      ++r.missing;
      continue;
    }
    const double ri = p.radius[iu], rj = p.radius[static_cast<std::size_t>(v)];
    shear_from_tangential_force(cp, c.overlap, ri * rj / (ri + rj), ft, s);
    const double sign = static_cast<std::size_t>(u) == row ? 1.0 : -1.0;
    rows.s0[k] = sign * s[0];
    rows.s1[k] = sign * s[1];
    rows.s2[k] = sign * s[2];
    ++r.pairs;
  }
  rows.mark_live();
  sim.evaluate_contacts();
  return r;
}

}  // namespace forceline::core
