#include "ensemble/measures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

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
    if (count[i] < 2)
      ++rattlers;
    else
      sum_nr += count[i];
  }
  if (mobile) {
    c.mean = sum / static_cast<double>(mobile);
    c.rattler_fraction = static_cast<double>(rattlers) / static_cast<double>(mobile);
    if (mobile > rattlers) c.mean_no_rattlers = sum_nr / static_cast<double>(mobile - rattlers);
  }
  return c;
}

double solid_fraction(const core::Particles& p, bool planar, double ax, double ay, double radius,
                      double z0, double z1, double slab_length) {
  const bool strip = planar || slab_length > 0;
  double v = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.flags[i] & core::kFrozen) continue;
    if (p.z[i] < z0 || p.z[i] > z1) continue;
    const double c = strip ? std::fabs(p.x[i] - ax) : std::hypot(p.x[i] - ax, p.y[i] - ay);
    if (c >= radius) continue;
    const double r = p.radius[i];
    v += planar ? M_PI * r * r : 4.0 / 3.0 * M_PI * r * r * r;
  }
  const double section = planar  ? 2 * radius
                         : strip ? 2 * radius * slab_length
                                 : M_PI * radius * radius;
  return v / (section * (z1 - z0));
}

PackingReport measure_packing(const Experiment& e, core::Simulation& sim) {
  sim.evaluate_contacts();
  const auto& p = sim.particles();
  PackingReport r;
  r.mobile = sim.mobile_count();
  r.frozen = p.size() - r.mobile;
  const bool axisym = e.geometry == Geometry::pile && !e.planar;
  double extent = 0;  // over every particle, frozen base included
  for (std::size_t i = 0; i < p.size(); ++i)
    extent = std::max(extent, axisym ? std::hypot(p.x[i] - e.axis_x, p.y[i] - e.axis_y)
                                     : std::fabs(p.x[i] - e.axis_x));
  r.surface = free_surface(p, axisym, e.axis_x, e.axis_y, extent + 1);
  r.R = e.deletion && e.deletion->radial ? e.deletion->radius : extent;
  const double base = e.base ? e.base->top : 0.0;
  double zs = 1e300;
  for (const auto& s : r.surface)
    if (s.coord < 0.3 * r.R) zs = std::min(zs, s.height);
  // Margins of 2 d_p keep the layered grains on the base and the loose ones under the
  // surface out of the probe; a pile lower than kTallPile at the axis keeps 1 d_p (its band
  // would otherwise be a sliver), and a band under kMinBand (fewer than ~2 layers of
  // centres, whose count is then mostly the layering) is not measured.
  constexpr double kTallPile = 7.0, kMinBand = 1.5;
  const double margin = zs - base >= kTallPile ? 2.0 : 1.0;
  r.probe_radius = 0.3 * r.R;
  r.probe_z0 = base + margin;
  r.probe_z1 = zs - margin;
  // a 3-D packing periodic along y (the rectangular silo: walls at x = +-W/2) is probed in
  // a slab over the whole period, as its free surface is binned along x alone; a cylinder
  // about (axis_x, axis_y) there would lie half outside the period's [lo, hi)
  const core::Box& box = e.model.box;
  const double slab = !e.planar && !axisym && box.periodic[1] ? box.length(1) : 0.0;
  r.probe_slab = slab;
  r.solid_fraction = r.probe_z1 - r.probe_z0 >= kMinBand
                         ? solid_fraction(p, e.planar, e.axis_x, e.axis_y, r.probe_radius,
                                          r.probe_z0, r.probe_z1, slab)
                         : std::numeric_limits<double>::quiet_NaN();
  r.coordination = coordination(sim);
  r.has_angle = e.geometry == Geometry::pile;
  if (r.has_angle) r.angle_of_repose = angle_of_repose(r.surface, r.R);
  return r;
}

std::string format_packing(const Experiment& e, const PackingReport& r) {
  char buf[512];
  std::string out;
  if (std::isfinite(r.solid_fraction))
    std::snprintf(buf, sizeof buf,
                  "%s fraction %.4f (grains with centres within %.1f of the %s, %.1f < z < %.1f)\n",
                  e.planar ? "area" : "solid", r.solid_fraction, r.probe_radius,
                  r.probe_slab > 0 ? "mid-plane, over the period in y" : "axis", r.probe_z0,
                  r.probe_z1);
  else
    std::snprintf(buf, sizeof buf,
                  "%s fraction not measured (the packing is too low at the axis: probe band "
                  "%.1f < z < %.1f, under 1.5 d_p)\n",
                  e.planar ? "area" : "solid", r.probe_z0, r.probe_z1);
  out += buf;
  std::snprintf(
      buf, sizeof buf, "coordination %.3f, without rattlers (< 2 contacts, %.1f%%) %.3f\n",
      r.coordination.mean, 100 * r.coordination.rattler_fraction, r.coordination.mean_no_rattlers);
  out += buf;
  if (r.has_angle) {
    std::snprintf(
        buf, sizeof buf,
        "angle of repose %.2f deg (fit of the free surface over 0.25 R..0.8 R, R = %.1f)\n",
        r.angle_of_repose, r.R);
    out += buf;
  }
  return out;
}

}  // namespace forceline::ensemble
