#include "ensemble/reducers/network.hpp"

namespace forceline::ensemble::reducers {

double ContactNetwork::weight() const {
  double w = 0;
  for (std::size_t i = 0; i < particles(); ++i)
    if (!frozen[i]) w += mass[i] * gravity;
  return w;
}

ContactNetwork make_network(const core::Particles& p, const std::vector<core::Contact>& contacts,
                            const std::vector<core::Wall>& walls, double gravity, bool planar) {
  ContactNetwork n;
  n.id = p.id;
  n.x = p.x;
  n.y = p.y;
  n.z = p.z;
  n.radius = p.radius;
  n.mass = p.mass;
  n.fz = p.fz;
  n.vx = p.vx;
  n.vy = p.vy;
  n.vz = p.vz;
  n.release_time = p.release_time;
  n.frozen.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) n.frozen[i] = (p.flags[i] & core::kFrozen) ? 1 : 0;
  n.gravity = gravity;
  n.planar = planar;
  for (const auto& w : walls) n.wall_names.push_back(w.name);
  for (const auto& c : contacts) {
    n.a.push_back(c.i);
    n.b.push_back(c.j);
    n.wall.push_back(c.wall);
    n.nx.push_back(c.nx);
    n.ny.push_back(c.ny);
    n.nz.push_back(c.nz);
    n.fnx.push_back(c.fnx);
    n.fny.push_back(c.fny);
    n.fnz.push_back(c.fnz);
    n.ftx.push_back(c.ftx);
    n.fty.push_back(c.fty);
    n.ftz.push_back(c.ftz);
  }
  return n;
}

ContactNetwork from_simulation(const core::Simulation& sim) {
  const auto& p = sim.particles();
  bool planar = p.size() > 0;
  for (auto f : p.flags) planar = planar && (f & core::kPlanar);
  return make_network(p, sim.contacts(), sim.config().walls, -sim.config().gravity[2], planar);
}

ContactNetwork network_from_state(const ParticleState& s) {
  double gravity = 1.0;
  if (s.provenance.experiment.contains("gravity"))
    gravity = -s.provenance.experiment["gravity"][2].get<double>();
  return make_network(s.particles, s.contacts, s.walls, gravity, s.planar);
}

bool partner_below(const ContactNetwork& n, std::size_t k, std::size_t p) {
  const auto a = static_cast<std::size_t>(n.a[k]);
  if (n.b[k] < 0) return p == a && n.nz[k] > 0;  // wall: contact point below a's centre
  const auto b = static_cast<std::size_t>(n.b[k]);
  const std::size_t q = p == a ? b : a;
  return n.z[q] < n.z[p];
}

void force_on(const ContactNetwork& n, std::size_t k, std::size_t p, ForceChoice which,
              double f[3]) {
  const double s = p == static_cast<std::size_t>(n.a[k]) ? 1.0 : -1.0;
  f[0] = s * n.fnx[k];
  f[1] = s * n.fny[k];
  f[2] = s * n.fnz[k];
  if (which == ForceChoice::total) {
    f[0] += s * n.ftx[k];
    f[1] += s * n.fty[k];
    f[2] += s * n.ftz[k];
  }
}

void force_below(const ContactNetwork& n, const Incidence& inc, std::size_t p, ForceChoice which,
                 double f[3]) {
  f[0] = f[1] = f[2] = 0;
  for (auto q = inc.offsets[p]; q < inc.offsets[p + 1]; ++q) {
    const auto k = static_cast<std::size_t>(inc.contacts[static_cast<std::size_t>(q)]);
    if (!partner_below(n, k, p)) continue;
    double g[3];
    force_on(n, k, p, which, g);
    for (int d = 0; d < 3; ++d) f[d] -= g[d];
  }
}

Incidence incidence(const ContactNetwork& n) {
  Incidence inc;
  inc.offsets.assign(n.particles() + 1, 0);
  for (std::size_t k = 0; k < n.contacts(); ++k) {
    ++inc.offsets[static_cast<std::size_t>(n.a[k]) + 1];
    if (n.b[k] >= 0) ++inc.offsets[static_cast<std::size_t>(n.b[k]) + 1];
  }
  for (std::size_t i = 0; i < n.particles(); ++i) inc.offsets[i + 1] += inc.offsets[i];
  inc.contacts.resize(static_cast<std::size_t>(inc.offsets.back()));
  std::vector<std::int32_t> fill(inc.offsets.begin(), inc.offsets.end() - 1);
  for (std::size_t k = 0; k < n.contacts(); ++k) {
    inc.contacts[static_cast<std::size_t>(fill[static_cast<std::size_t>(n.a[k])]++)] =
        static_cast<std::int32_t>(k);
    if (n.b[k] >= 0)
      inc.contacts[static_cast<std::size_t>(fill[static_cast<std::size_t>(n.b[k])]++)] =
          static_cast<std::int32_t>(k);
  }
  return inc;
}

}  // namespace forceline::ensemble::reducers
