#include "ensemble/measures.hpp"

#include <algorithm>
#include <cmath>

namespace forceline::ensemble {

std::vector<SurfacePoint> free_surface(const core::Particles& p, bool axisymmetric, double ax,
                                       double ay, double extent, double bin, bool fold) {
  const double lo = (axisymmetric || fold) ? 0.0 : -extent;
  const auto nb = static_cast<std::size_t>(std::ceil((extent - lo) / bin));
  std::vector<double> top(nb, -1e300);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.flags[i] & core::kFrozen) continue;
    double c = axisymmetric ? std::hypot(p.x[i] - ax, p.y[i] - ay) : p.x[i] - ax;
    if (!axisymmetric && fold) c = std::fabs(c);
    const double k = std::floor((c - lo) / bin);
    if (k < 0 || k >= static_cast<double>(nb)) continue;
    auto& t = top[static_cast<std::size_t>(k)];
    t = std::max(t, p.z[i] + p.radius[i]);
  }
  std::vector<SurfacePoint> raw;
  for (std::size_t k = 0; k < nb; ++k)
    if (top[k] > -1e299) raw.push_back({lo + (static_cast<double>(k) + 0.5) * bin, top[k]});
  std::vector<SurfacePoint> out(raw.size());
  for (std::size_t k = 0; k < raw.size(); ++k) {
    const std::size_t a = k == 0 ? 0 : k - 1, b = std::min(raw.size() - 1, k + 1);
    double s = 0;
    for (std::size_t q = a; q <= b; ++q) s += raw[q].height;
    out[k] = {raw[k].coord, s / static_cast<double>(b - a + 1)};
  }
  return out;
}

double angle_of_repose(const std::vector<SurfacePoint>& s, double R) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (const auto& q : s) {
    if (q.coord < 0.25 * R || q.coord > 0.8 * R) continue;
    sx += q.coord;
    sy += q.height;
    sxx += q.coord * q.coord;
    sxy += q.coord * q.height;
    ++n;
  }
  if (n < 2) return NAN;
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  return std::atan(-slope) * 180.0 / M_PI;
}

Coordination coordination(const core::Simulation& sim) {
  const auto& p = sim.particles();
  std::vector<int> count(p.size(), 0);
  Coordination c;
  for (const auto& k : sim.contacts()) {
    if (k.overlap <= 0) continue;
    ++count[static_cast<std::size_t>(k.i)];
    if (k.j >= 0) ++count[static_cast<std::size_t>(k.j)];
    ++c.contacts;
  }
  std::size_t mobile = 0, rattlers = 0;
  double sum = 0, sum_nr = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.flags[i] & core::kFrozen) continue;
    ++mobile;
    sum += count[i];
    if (count[i] < 2) ++rattlers;
    else sum_nr += count[i];
  }
  if (mobile) {
    c.mean = sum / static_cast<double>(mobile);
    c.rattler_fraction = static_cast<double>(rattlers) / static_cast<double>(mobile);
    if (mobile > rattlers) c.mean_no_rattlers = sum_nr / static_cast<double>(mobile - rattlers);
  }
  return c;
}

double solid_fraction(const core::Particles& p, bool planar, double ax, double ay, double radius,
                      double z0, double z1) {
  double v = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.flags[i] & core::kFrozen) continue;
    if (p.z[i] < z0 || p.z[i] > z1) continue;
    const double c = planar ? std::fabs(p.x[i] - ax) : std::hypot(p.x[i] - ax, p.y[i] - ay);
    if (c >= radius) continue;
    const double r = p.radius[i];
    v += planar ? M_PI * r * r : 4.0 / 3.0 * M_PI * r * r * r;
  }
  const double volume = planar ? 2 * radius * (z1 - z0) : M_PI * radius * radius * (z1 - z0);
  return v / volume;
}

}  // namespace forceline::ensemble
