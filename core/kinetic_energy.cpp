#include "core/kinetic_energy.hpp"

namespace forceline::core {

std::array<double, 2> particle_kinetic_energy(const Particles& p, std::size_t i) {
  const double m = p.mass[i];
  const double v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
  const double w2 = p.wx[i] * p.wx[i] + p.wy[i] * p.wy[i] + p.wz[i] * p.wz[i];
  return {0.5 * m * v2, 0.5 * kSphereInertia * m * p.radius[i] * p.radius[i] * w2};
}

double mobile_kinetic_energy(const Particles& p, bool translational_only) {
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.flags[i] & kFrozen) continue;
    const auto k = particle_kinetic_energy(p, i);
    e += translational_only ? k[0] : k[0] + k[1];
  }
  return e;
}

EnergyHolder most_energetic(const Particles& p, bool translational_only) {
  double total = 0, best = -1, best_tr = 0, best_rot = 0;
  EnergyHolder h;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.flags[i] & kFrozen) continue;
    const auto [tr, rot] = particle_kinetic_energy(p, i);
    const double read = translational_only ? tr : tr + rot;
    total += read;
    if (read > best) {
      best = read;
      best_tr = tr;
      best_rot = rot;
      h.index = i;
    }
  }
  if (best > 0 && total > 0) {
    h.share = best / total;
    h.rotational_share = best_rot / (best_tr + best_rot);
  }
  return h;
}

std::size_t mobile_count(const Particles& p) {
  std::size_t c = 0;
  for (auto f : p.flags) c += !(f & kFrozen);
  return c;
}

}  // namespace forceline::core
