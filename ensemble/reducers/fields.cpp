#include "ensemble/reducers/fields.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace forceline::ensemble::reducers {

namespace {
void add_unit(std::vector<double>& c, std::vector<double>& z, std::vector<double>& n, long bin,
              double vc, double vz) {
  const double m = std::hypot(vc, vz);
  if (bin < 0 || !(m > 0)) return;
  c[static_cast<std::size_t>(bin)] += vc / m;
  z[static_cast<std::size_t>(bin)] += vz / m;
  n[static_cast<std::size_t>(bin)] += 1;
}
}  // namespace

void add_force_lines(const ContactNetwork& n, const Incidence& inc, const BinGrid& grid,
                     ForceChoice which, std::vector<double>& c, std::vector<double>& z,
                     std::vector<double>& count) {
  for (std::size_t i = 0; i < n.particles(); ++i) {
    if (n.frozen[i]) continue;
    double ex, ey, f[3];
    grid.lateral_axis(n.x[i], n.y[i], ex, ey);
    force_below(n, inc, i, which, f);
    add_unit(c, z, count, grid.index(grid.lateral(n.x[i], n.y[i]), n.z[i]), f[0] * ex + f[1] * ey,
             f[2]);
  }
}

Fields::Fields(const BinGrid& g) : grid(g) {
  for (auto* v : sums(*this)) v->assign(g.size(), 0.0);
}

void Fields::add(const ContactNetwork& n, const SweepResult& sweep, const WalkGraph& g,
                 const NetworkOptions& opt) {
  const Incidence inc = incidence(n);
  add_force_lines(n, inc, grid, opt.line_force, line_c, line_z, line_n);
  double last_release = 0;
  for (std::size_t i = 0; i < n.particles(); ++i) {
    if (n.frozen[i]) continue;
    double ex, ey;
    grid.lateral_axis(n.x[i], n.y[i], ex, ey);
    const long bin = grid.index(grid.lateral(n.x[i], n.y[i]), n.z[i]);
    const double t_rel = i < n.release_time.size() ? n.release_time[i] : -1.0;
    last_release = std::max(last_release, t_rel);
    if (bin >= 0) {
      particles[static_cast<std::size_t>(bin)] += 1;
      particle_contacts[static_cast<std::size_t>(bin)] += inc.offsets[i + 1] - inc.offsets[i];
      if (t_rel >= 0) {
        release[static_cast<std::size_t>(bin)] += t_rel;
        released[static_cast<std::size_t>(bin)] += 1;
      }
    }
    // random-walk line: sum_j n_ij F_ij / sum_j F_ij
    double rx = 0, ry = 0, rz = 0, sum = 0;
    for (auto e = g.offsets[i]; e < g.offsets[i + 1]; ++e) {
      const auto k = static_cast<std::size_t>(g.contact[static_cast<std::size_t>(e)]);
      const double F = sweep.carried[k];
      const double s = static_cast<std::size_t>(n.a[k]) == i ? -1.0 : 1.0;  // n from i to j
      rx += s * n.nx[k] * F;
      ry += s * n.ny[k] * F;
      rz += s * n.nz[k] * F;
      sum += F;
    }
    if (sum > 0) add_unit(rw_c, rw_z, rw_n, bin, (rx * ex + ry * ey) / sum, rz / sum);
  }
  for (std::size_t k = 0; k < n.contacts(); ++k) {
    const auto a = static_cast<std::size_t>(n.a[k]);
    // branch vector from b (or the wall's contact point) to a, and the contact point
    double lx, ly, lz;
    if (n.b[k] >= 0) {
      const auto b = static_cast<std::size_t>(n.b[k]);
      lx = n.x[a] - n.x[b];
      ly = n.y[a] - n.y[b];
      lz = n.z[a] - n.z[b];
    } else {
      lx = n.radius[a] * n.nx[k];
      ly = n.radius[a] * n.ny[k];
      lz = n.radius[a] * n.nz[k];
    }
    const double d = std::sqrt(lx * lx + ly * ly + lz * lz);
    const double frac = n.b[k] >= 0 ? n.radius[a] / d : 1.0;
    const double px = n.x[a] - frac * lx, py = n.y[a] - frac * ly, pz = n.z[a] - frac * lz;
    const long bin = grid.index(grid.lateral(px, py), pz);
    if (bin < 0) continue;
    double ex, ey;
    grid.lateral_axis(px, py, ex, ey);
    const double f_c = (n.fnx[k] + n.ftx[k]) * ex + (n.fny[k] + n.fty[k]) * ey;
    const double f_z = n.fnz[k] + n.ftz[k];
    const double l_c = lx * ex + ly * ey;
    const auto ub = static_cast<std::size_t>(bin);
    const double V = grid.volume(static_cast<int>(bin % grid.nc));
    s_cc[ub] += f_c * l_c / V;
    s_cz[ub] += 0.5 * (f_c * lz + f_z * l_c) / V;
    s_zz[ub] += f_z * lz / V;
    const double nc = n.nx[k] * ex + n.ny[k] * ey;
    fab_cc[ub] += nc * nc;
    fab_cz[ub] += nc * n.nz[k];
    fab_zz[ub] += n.nz[k] * n.nz[k];
    contacts[ub] += 1;
  }
  deposition_end += last_release;
  ++states;
}

void Fields::merge(const Fields& o) {
  const auto mine = sums(*this);
  const auto theirs = sums(o);
  for (std::size_t k = 0; k < mine.size(); ++k) add_sums(*mine[k], *theirs[k]);
  deposition_end += o.deposition_end;
  states += o.states;
}

std::vector<double> Fields::mean(const std::vector<double>& sum, const std::vector<double>& count) {
  std::vector<double> m(sum.size(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t q = 0; q < m.size(); ++q)
    if (count[q] > 0) m[q] = sum[q] / count[q];
  return m;
}

Line trace_line(const BinGrid& g, const std::vector<double>& vc, const std::vector<double>& vz,
                double c0, double z0, double h, int max_steps, bool downwards) {
  // bilinear interpolation between bin centres; false where any corner is undefined
  auto field = [&](double c, double z, double& dc, double& dz) {
    const double fi = (c - g.c0) / g.dc - 0.5, fk = (z - g.z0) / g.dz - 0.5;
    int i = static_cast<int>(std::floor(fi)), k = static_cast<int>(std::floor(fk));
    double ti = fi - i, tk = fk - k;
    // clamp to the outermost centres (half a bin at the edges)
    if (i < 0) {
      i = 0;
      ti = 0;
    }
    if (k < 0) {
      k = 0;
      tk = 0;
    }
    if (i >= g.nc - 1) {
      i = std::max(0, g.nc - 2);
      ti = g.nc == 1 ? 0 : 1;
    }
    if (k >= g.nz - 1) {
      k = std::max(0, g.nz - 2);
      tk = g.nz == 1 ? 0 : 1;
    }
    if (c < g.c0 || c > g.c0 + g.nc * g.dc || z < g.z0 || z > g.z0 + g.nz * g.dz) return false;
    // the line ends where the bin holding the point has no data; next to empty bins (a free
    // surface, the edge of the packing) it interpolates between the corners that have data
    const int own_i = std::min(g.nc - 1, static_cast<int>(std::floor((c - g.c0) / g.dc)));
    const int own_k = std::min(g.nz - 1, static_cast<int>(std::floor((z - g.z0) / g.dz)));
    const auto own = static_cast<std::size_t>(own_k * g.nc + own_i);
    if (std::isnan(vc[own]) || std::isnan(vz[own])) return false;
    double a = 0, b = 0;
    for (int di = 0; di <= 1; ++di)
      for (int dk = 0; dk <= 1; ++dk) {
        const int ii = std::min(i + di, g.nc - 1), kk = std::min(k + dk, g.nz - 1);
        const double w = (di ? ti : 1 - ti) * (dk ? tk : 1 - tk);
        const auto q = static_cast<std::size_t>(kk * g.nc + ii);
        if (w == 0 || std::isnan(vc[q]) || std::isnan(vz[q])) continue;
        a += w * vc[q];  // the direction is normalised below: no need to renormalise w
        b += w * vz[q];
      }
    const double m = std::hypot(a, b);
    if (!(m > 0)) return false;
    // force lines are oriented downwards; a velocity is followed as it is
    const double s = downwards && b > 0 ? -1.0 : 1.0;
    dc = s * a / m;
    dz = s * b / m;
    return true;
  };
  Line line{{c0, z0}};
  double c = c0, z = z0;
  for (int s = 0; s < max_steps; ++s) {
    double k1c, k1z, k2c, k2z, k3c, k3z, k4c, k4z;
    if (!field(c, z, k1c, k1z)) break;
    if (!field(c + 0.5 * h * k1c, z + 0.5 * h * k1z, k2c, k2z)) break;
    if (!field(c + 0.5 * h * k2c, z + 0.5 * h * k2z, k3c, k3z)) break;
    if (!field(c + h * k3c, z + h * k3z, k4c, k4z)) break;
    c += h / 6 * (k1c + 2 * k2c + 2 * k3c + k4c);
    z += h / 6 * (k1z + 2 * k2z + 2 * k3z + k4z);
    if (g.axisymmetric && c < 0) c = -c;  // reflect through the axis
    line.emplace_back(c, z);
  }
  return line;
}

std::vector<Line> trace_from_top(const BinGrid& g, const std::vector<double>& count,
                                 const std::vector<double>& vc, const std::vector<double>& vz,
                                 int max_steps, bool downwards) {
  std::vector<Line> lines;
  const auto nc = static_cast<std::size_t>(g.nc);
  for (int i = 0; i < g.nc; ++i)
    for (int k = g.nz - 1; k >= 0; --k) {
      const auto b = static_cast<std::size_t>(k) * nc + static_cast<std::size_t>(i);
      if (count[b] == 0 || (k + 1 < g.nz && count[b + nc] > 0)) continue;
      lines.push_back(
          trace_line(g, vc, vz, g.centre_c(i), g.centre_z(k), 0.25, max_steps, downwards));
      break;
    }
  return lines;
}

void Tractions::resize() {
  base_zz.assign(base_grid.size(), 0.0);
  base_cz.assign(base_grid.size(), 0.0);
  base_rw.assign(base_grid.size(), 0.0);
  wall_xz.assign(static_cast<std::size_t>(wall_nz), 0.0);
  wall_rw.assign(static_cast<std::size_t>(wall_nz), 0.0);
}

void Tractions::add(const ContactNetwork& n, const SweepResult& sweep) {
  const auto& g = base_grid;
  for (std::size_t k = 0; k < n.contacts(); ++k) {
    const auto a = static_cast<std::size_t>(n.a[k]);
    // the grain side of the contact and the boundary side
    std::size_t grain;
    double sign;  // force on the grain = sign * (fn + ft)
    bool base;
    double bx, by, bz;  // boundary point (frozen centre or wall contact point)
    if (n.b[k] < 0) {
      grain = a;
      sign = 1;
      bx = n.x[a] - n.radius[a] * n.nx[k];
      by = n.y[a] - n.radius[a] * n.ny[k];
      bz = n.z[a] - n.radius[a] * n.nz[k];
      base = n.nz[k] > 0.5;  // a floor
    } else {
      const auto b = static_cast<std::size_t>(n.b[k]);
      if (n.frozen[a] == n.frozen[b]) continue;
      grain = n.frozen[a] ? b : a;
      sign = n.frozen[a] ? -1.0 : 1.0;
      const std::size_t f = n.frozen[a] ? a : b;
      bx = n.x[f];
      by = n.y[f];
      bz = n.z[f];
      base = bz < base_top;
    }
    (void)grain;
    const double gx = sign * (n.fnx[k] + n.ftx[k]);
    const double gy = sign * (n.fny[k] + n.fty[k]);
    const double gz = sign * (n.fnz[k] + n.ftz[k]);
    const double F_rw = sweep.carried[k];
    if (base) {
      const long bin = g.index(g.lateral(bx, by), g.z0 + 0.5 * g.dz);
      if (bin < 0) continue;
      double ex, ey;
      g.lateral_axis(bx, by, ex, ey);
      if (!g.axisymmetric && bx < g.axis_x) ex = -1;  // "inwards": towards the centre plane
      base_zz[static_cast<std::size_t>(bin)] += gz;   // the base pushes up: compression
      base_cz[static_cast<std::size_t>(bin)] += -(gx * ex + gy * ey);  // pushes inwards > 0
      base_rw[static_cast<std::size_t>(bin)] += F_rw;
    } else {
      const long kz = static_cast<long>(std::floor(bz / wall_dz));
      if (kz < 0 || kz >= wall_nz) continue;
      wall_xz[static_cast<std::size_t>(kz)] += gz;  // the wall pushes the grains up
      wall_rw[static_cast<std::size_t>(kz)] += F_rw;
    }
  }
  ++states;
}

void Tractions::merge(const Tractions& o) {
  for (std::size_t q = 0; q < base_zz.size(); ++q) {
    base_zz[q] += o.base_zz[q];
    base_cz[q] += o.base_cz[q];
    base_rw[q] += o.base_rw[q];
  }
  for (std::size_t q = 0; q < wall_xz.size(); ++q) {
    wall_xz[q] += o.wall_xz[q];
    wall_rw[q] += o.wall_rw[q];
  }
  states += o.states;
}

double Tractions::base_area(int i, bool planar) const {
  const auto& g = base_grid;
  if (g.axisymmetric) {
    const double r0 = std::max(0.0, g.c0 + i * g.dc), r1 = g.c0 + (i + 1) * g.dc;
    return M_PI * (r1 * r1 - r0 * r0);
  }
  return g.dc * (planar ? 1.0 : period);
}

WeightBalance weight_balance(const ContactNetwork& n) {
  WeightBalance w;
  w.weight = n.weight();
  for (std::size_t k = 0; k < n.contacts(); ++k) {
    const auto a = static_cast<std::size_t>(n.a[k]);
    const double fz = n.fnz[k] + n.ftz[k];  // on a
    if (n.b[k] < 0) {
      w.boundary += fz;
    } else {
      const auto b = static_cast<std::size_t>(n.b[k]);
      if (n.frozen[b] && !n.frozen[a])
        w.boundary += fz;
      else if (n.frozen[a] && !n.frozen[b])
        w.boundary -= fz;
    }
  }
  for (std::size_t i = 0; i < n.particles(); ++i)
    if (!n.frozen[i]) w.residual += n.fz[i];
  return w;
}

}  // namespace forceline::ensemble::reducers
