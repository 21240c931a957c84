#include "ensemble/reducers/random_walks.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace forceline::ensemble::reducers {

namespace {
std::uint64_t splitmix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double uniform(std::uint64_t& s) {
  return static_cast<double>(splitmix(s) >> 11) * 0x1.0p-53;
}
}  // namespace

WalkGraph build_walk_graph(const ContactNetwork& n, const NetworkOptions& opt) {
  const std::size_t np = n.particles();
  const Incidence inc = incidence(n);
  WalkGraph g;
  g.offsets.assign(np + 1, 0);
  g.weight.assign(np, 0.0);
  for (std::size_t i = 0; i < np; ++i) {
    g.offsets[i + 1] = g.offsets[i];
    if (n.frozen[i]) continue;
    g.weight[i] = n.mass[i] * n.gravity;
    double sum = 0;
    const auto first = g.p.size();
    for (auto q = inc.offsets[i]; q < inc.offsets[i + 1]; ++q) {
      const auto k = static_cast<std::size_t>(inc.contacts[static_cast<std::size_t>(q)]);
      if (!partner_below(n, k, i)) continue;
      double f[3];
      force_on(n, k, i, opt.walk_force, f);
      const double mag = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
      const auto a = static_cast<std::size_t>(n.a[k]);
      g.contact.push_back(static_cast<std::int32_t>(k));
      g.target.push_back(n.b[k] < 0 ? -1 : static_cast<std::int32_t>(a == i ? n.b[k] : n.a[k]));
      g.p.push_back(mag);
      sum += mag;
    }
    if (sum > 0) {
      for (std::size_t e = first; e < g.p.size(); ++e) g.p[e] /= sum;
    } else {  // contacts below carrying no force: nowhere to go (stranded)
      g.contact.resize(first);
      g.target.resize(first);
      g.p.resize(first);
    }
    g.offsets[i + 1] = static_cast<std::int32_t>(g.p.size());
  }
  for (std::size_t i = 0; i < np; ++i)
    if (!n.frozen[i]) g.order.push_back(static_cast<std::int32_t>(i));
  std::stable_sort(g.order.begin(), g.order.end(), [&](std::int32_t u, std::int32_t v) {
    return n.z[static_cast<std::size_t>(u)] > n.z[static_cast<std::size_t>(v)];
  });
  return g;
}

double SweepResult::conservation_error() const {
  double boundary = frozen_load + stranded;
  for (double w : wall_load) boundary += w;
  return weight > 0 ? (boundary - weight) / weight : 0.0;
}

SweepResult exact_sweep(const ContactNetwork& n, const WalkGraph& g) {
  SweepResult r;
  const std::size_t np = n.particles();
  r.load.assign(np, 0.0);
  r.carried.assign(n.contacts(), 0.0);
  r.wall_load.assign(n.wall_names.size(), 0.0);
  std::size_t nwalls = r.wall_load.size();
  for (std::size_t k = 0; k < n.contacts(); ++k)
    if (n.b[k] < 0) nwalls = std::max(nwalls, static_cast<std::size_t>(n.wall[k]) + 1);
  r.wall_load.resize(nwalls, 0.0);
  for (std::size_t i = 0; i < np; ++i) r.weight += g.weight[i];
  // down edges go strictly down in z, so decreasing height is a topological order
  for (const std::int32_t si : g.order) {
    const auto i = static_cast<std::size_t>(si);
    const double out = r.load[i] + g.weight[i];
    const auto e0 = static_cast<std::size_t>(g.offsets[i]),
               e1 = static_cast<std::size_t>(g.offsets[i + 1]);
    if (e0 == e1) {
      r.stranded += out;
      ++r.stranded_particles;
      continue;
    }
    for (std::size_t e = e0; e < e1; ++e) {
      const double F = out * g.p[e];
      const auto k = static_cast<std::size_t>(g.contact[e]);
      r.carried[k] = F;
      if (g.target[e] < 0) {
        r.wall_load[static_cast<std::size_t>(n.wall[k])] += F;
      } else {
        r.load[static_cast<std::size_t>(g.target[e])] += F;
      }
    }
  }
  for (std::size_t i = 0; i < np; ++i)
    if (n.frozen[i]) r.frozen_load += r.load[i];
  return r;
}

Walks monte_carlo_walks(const ContactNetwork& n, const WalkGraph& g,
                        const std::vector<std::int32_t>& starts, int per_start,
                        std::uint64_t seed) {
  Walks w;
  w.offsets.push_back(0);
  std::uint64_t walk_index = 0;
  for (const std::int32_t s : starts) {
    for (int k = 0; k < per_start; ++k, ++walk_index) {
      std::uint64_t state = seed ^ (walk_index * 0xD1B54A32D192ED03ull);
      std::size_t i = static_cast<std::size_t>(s);
      w.start.push_back(s);
      w.x.push_back(n.x[i]);
      w.y.push_back(n.y[i]);
      w.z.push_back(n.z[i]);
      w.contact.push_back(-1);
      bool stranded = false;
      while (true) {
        if (n.frozen[i]) break;
        const auto e0 = static_cast<std::size_t>(g.offsets[i]),
                   e1 = static_cast<std::size_t>(g.offsets[i + 1]);
        if (e0 == e1) {
          stranded = true;
          break;
        }
        const double u = uniform(state);
        std::size_t e = e0;
        double acc = g.p[e0];
        while (e + 1 < e1 && u >= acc) acc += g.p[++e];
        const auto c = static_cast<std::size_t>(g.contact[e]);
        w.contact.push_back(static_cast<std::int32_t>(c));
        if (g.target[e] < 0) {  // the wall's contact point, x_i - R_i n
          w.x.push_back(n.x[i] - n.radius[i] * n.nx[c]);
          w.y.push_back(n.y[i] - n.radius[i] * n.ny[c]);
          w.z.push_back(n.z[i] - n.radius[i] * n.nz[c]);
          break;
        }
        i = static_cast<std::size_t>(g.target[e]);
        w.x.push_back(n.x[i]);
        w.y.push_back(n.y[i]);
        w.z.push_back(n.z[i]);
      }
      w.stranded.push_back(stranded ? 1 : 0);
      w.offsets.push_back(static_cast<std::int64_t>(w.x.size()));
    }
  }
  return w;
}

}  // namespace forceline::ensemble::reducers
