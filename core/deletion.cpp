#include "core/deletion.hpp"

#include <vector>

namespace forceline::core {

std::size_t apply_deletion(Simulation& sim, const DeletionRule& rule) {
  const Particles& p = sim.particles();
  std::vector<unsigned char> keep(p.size(), 1);
  std::size_t removed = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!(p.flags[i] & kFrozen) && rule.removes(p.x[i], p.y[i], p.z[i])) {
      keep[i] = 0;
      ++removed;
    }
  if (removed) sim.remove_particles(keep);
  return removed;
}

std::size_t remove_fallen_below_box(Simulation& sim) {
  const SimulationConfig& cfg = sim.config();
  if (cfg.box.periodic[2] || !(cfg.gravity[2] < 0)) return 0;
  DeletionRule below;
  below.z_below = cfg.box.lo[2];
  return apply_deletion(sim, below);
}

}  // namespace forceline::core
