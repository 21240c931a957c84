#include "ensemble/reducers/analysis.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "ensemble/measures.hpp"
#include "ensemble/reducers/drift_fits.hpp"
#include "io/atomic_write.hpp"
#include "io/hdf5_file.hpp"

namespace forceline::ensemble::reducers {

namespace {

// The grid depends on the experiment only, so that every shard of an ensemble bins alike.
BinGrid make_grid(const Experiment& e, double bin) {
  BinGrid g;
  g.axisymmetric =
      (e.geometry == Geometry::pile && !e.planar) || e.geometry == Geometry::cylindrical_silo;
  g.axis_x = e.axis_x;
  g.axis_y = e.axis_y;
  g.dc = bin;
  g.dz = bin;
  const double base = e.base ? e.base->top : 0.0;
  const auto& box = e.model.box;
  double extent = g.axisymmetric ? std::max({box.hi[0] - e.axis_x, e.axis_x - box.lo[0],
                                             box.hi[1] - e.axis_y, e.axis_y - box.lo[1]})
                                 : std::max(box.hi[0] - e.axis_x, e.axis_x - box.lo[0]);
  const double height = box.hi[2] - base;
  // the lateral span ends on the reference planes where the experiment has them (silo walls:
  // the side walls' inner planes; piles: the deletion radius), with bins fitted to it
  double span = extent;
  for (const auto& w : e.side_walls) span = std::max(span, std::fabs(w.inner - e.axis_x));
  if (!e.side_walls.empty()) span = std::fabs(e.side_walls.front().inner - e.axis_x);
  for (const auto& w : e.model.walls)
    if (w.kind == core::WallKind::plane && w.axis == 0)
      span = std::fabs(w.position - e.axis_x);
    else if (w.kind == core::WallKind::cylinder && !std::isfinite(w.zlo))
      span = w.radius;
  if (e.deletion && e.deletion->radial) span = e.deletion->radius;
  const double full = g.axisymmetric ? span : 2 * span;
  g.nc = std::max(1, static_cast<int>(std::lround(full / bin)));
  g.dc = full / g.nc;
  g.c0 = g.axisymmetric ? 0.0 : -span;
  g.z0 = base;
  g.nz = std::max(1, static_cast<int>(std::ceil(height / bin)));
  // a 3-D rectangular silo's bins span the box along y (its period)
  if (!g.axisymmetric && !e.planar) g.thickness = box.length(1);
  return g;
}

// The points of the cubic fit (eq. 2.7b): every bin with walks in the depth window, at
// c = r (or |x|: a 2-D pile folded about its axis, u_x odd), weighted by its step count.
DriftPoints pile_drift_points(const AnalysisResult& r, const AnalysisOptions& opt) {
  const auto& g = r.grid;
  const auto u = r.drift.u();
  DriftPoints p;
  for (int k = 0; k < g.nz; ++k) {
    const double z = g.centre_z(k) - g.z0;
    const double depth = r.height - z;
    if (depth < opt.depth_window_lo * r.height || depth > opt.depth_window_hi * r.height) continue;
    for (int i = 0; i < g.nc; ++i) {
      const auto b = static_cast<std::size_t>(k * g.nc + i);
      if (r.drift.steps[b] == 0 || !std::isfinite(u[b])) continue;
      const double c = g.centre_c(i);
      p.c.push_back(std::fabs(c));
      p.z.push_back(z);
      p.u.push_back(c < 0 ? -u[b] : u[b]);
      p.weight.push_back(static_cast<double>(r.drift.steps[b]));
    }
  }
  return p;
}

void accumulate(std::vector<std::vector<double>>& per_state, const std::vector<double>& v) {
  per_state.push_back(v);
}

Profile mean_profile(const std::vector<std::vector<double>>& per_state,
                     const std::vector<double>& coordinate, const std::vector<double>& area) {
  Profile p;
  p.coordinate = coordinate;
  const std::size_t n = coordinate.size();
  const auto m = static_cast<double>(per_state.size());
  p.value.assign(n, 0.0);
  p.stderr_.assign(n, 0.0);
  for (std::size_t q = 0; q < n; ++q) {
    double s = 0, s2 = 0;
    for (const auto& v : per_state) {
      const double x = v[q] / area[q];
      s += x;
      s2 += x * x;
    }
    p.value[q] = s / m;
    const double var = m > 1 ? (s2 - s * s / m) / (m - 1) : 0.0;
    p.stderr_[q] =
        m > 1 ? std::sqrt(std::max(0.0, var) / m) : std::numeric_limits<double>::quiet_NaN();
  }
  return p;
}

}  // namespace

namespace {

// The result's layout: the grid, the surface bins and the tractions' bins and scales.
AnalysisResult start_result(const Experiment& e, const AnalysisOptions& opt) {
  const BinGrid grid = make_grid(e, opt.bin);
  AnalysisResult r(grid, e, opt.network.line_force);
  r.planar = e.planar;
  r.pile = e.geometry == Geometry::pile;
  const double span = grid.axisymmetric ? grid.c0 + grid.nc * grid.dc : -grid.c0;
  r.surface.bin = opt.surface_bin;
  const auto n_surface = static_cast<std::size_t>(std::ceil(span / opt.surface_bin));
  r.surface.height_sum.assign(n_surface, 0.0);
  r.surface.states.assign(n_surface, 0);
  r.tractions.base_top = e.base ? e.base->top : 0.0;
  r.tractions.base_grid = grid;
  r.tractions.base_grid.nz = 1;
  r.tractions.base_grid.z0 = -1e9;
  r.tractions.base_grid.dz = 2e9;
  r.tractions.wall_dz = opt.bin;
  r.tractions.wall_nz = grid.nz;
  r.tractions.period = e.planar ? 1.0 : e.model.box.length(1);
  r.tractions.perimeter = 2 * r.tractions.period;
  for (const auto& w : e.model.walls)  // a cylindrical silo: the outer wall's circumference
    if (w.kind == core::WallKind::cylinder && !std::isfinite(w.zlo))
      r.tractions.perimeter = 2 * M_PI * w.radius;
  r.tractions.resize();
  return r;
}

// The walks' lateral variance against depth, summed over the states weighted by groups.
struct VarianceSums {
  std::vector<double> var_x, var_y;
  std::vector<std::int64_t> groups;
};

// One state's sums folded into r (and v), in realisation order.
void add_state(AnalysisResult& r, VarianceSums& v, const ParticleState& st,
               const AnalysisOptions& opt) {
  const BinGrid& grid = r.grid;
  const ContactNetwork n = network_from_state(st);
  const WeightBalance wb = weight_balance(n);
  r.balance_error.push_back(wb.error());
  r.residual_fraction.push_back(wb.residual_fraction());
  const WalkGraph g = build_walk_graph(n, opt.network);
  const SweepResult sw = exact_sweep(n, g);
  r.walk_conservation.push_back(sw.conservation_error());
  r.stranded_fraction.push_back(sw.weight > 0 ? sw.stranded / sw.weight : 0.0);
  // per-realisation partial sums folded in realisation order: however the run was
  // sharded, the same states give bitwise the same fields (summing groups of realisations
  // first would reassociate the floating-point sums)
  Fields fs(grid);
  fs.add(n, sw, g, opt.network);
  r.fields.merge(fs);
  std::vector<double> layer(static_cast<std::size_t>(grid.nz), 0.0);
  for (int k = 0; k < grid.nz; ++k)
    for (int i = 0; i < grid.nc; ++i)
      layer[static_cast<std::size_t>(k)] +=
          fs.s_zz[static_cast<std::size_t>(k * grid.nc + i)] * grid.volume(i);
  r.layer_zz.push_back(std::move(layer));
  Tractions t = r.tractions;  // same layout, zero sums
  t.states = 0;
  t.resize();
  t.add(n, sw);
  accumulate(r.base_zz, t.base_zz);
  accumulate(r.base_cz, t.base_cz);
  accumulate(r.base_rw, t.base_rw);
  accumulate(r.wall_xz, t.wall_xz);
  accumulate(r.wall_rw, t.wall_rw);
  r.tractions.merge(t);
  // Monte-Carlo walks from start particles spread evenly through the packing
  std::vector<std::int32_t> mobile;
  for (const auto i : g.order) mobile.push_back(i);
  std::vector<std::int32_t> starts;
  const std::size_t stride =
      std::max<std::size_t>(1, mobile.size() / static_cast<std::size_t>(opt.max_starts));
  for (std::size_t q = 0; q < mobile.size(); q += stride) starts.push_back(mobile[q]);
  const Walks w = monte_carlo_walks(n, g, starts, opt.walks_per_start,
                                    realisation_seed(opt.seed, st.provenance.realisation));
  DriftField ds(grid);
  ds.add(w);
  r.drift.merge(ds);
  const Diffusivity d = diffusivity(w, opt.walks_per_start, opt.bin / 2, grid.nz * grid.dz, 0, 0);
  if (v.var_x.empty()) {
    v.var_x.assign(d.depth.size(), 0.0);
    v.var_y.assign(d.depth.size(), 0.0);
    v.groups.assign(d.depth.size(), 0);
    r.diffusivity.depth = d.depth;
  }
  for (std::size_t q = 0; q < d.depth.size(); ++q) {
    v.var_x[q] += d.var_x[q] * static_cast<double>(d.groups[q]);
    v.var_y[q] += d.var_y[q] * static_cast<double>(d.groups[q]);
    v.groups[q] += d.groups[q];
  }
  const double span = grid.axisymmetric ? grid.c0 + grid.nc * grid.dc : -grid.c0;
  const std::size_t n_surface = r.surface.height_sum.size();
  for (const auto& sp : free_surface(st.particles, grid.axisymmetric, grid.axis_x, grid.axis_y,
                                     span, opt.surface_bin, true)) {
    const auto q = static_cast<std::size_t>(std::floor(sp.coord / opt.surface_bin));
    if (q >= n_surface) continue;
    r.surface.height_sum[q] += sp.height - grid.z0;
    ++r.surface.states[q];
  }
}

// Ensemble diffusivity (Appendix E): group-weighted mean variance, D = slope / 2 of a
// straight fit over the depth range.
void fit_diffusivity(AnalysisResult& r, const VarianceSums& v, const AnalysisOptions& opt) {
  const double fit_lo = opt.fit_lo >= 0 ? opt.fit_lo : 0.1 * r.height;
  const double fit_hi = opt.fit_hi >= 0 ? opt.fit_hi : 0.6 * r.height;
  auto& D = r.diffusivity;
  D.var_x.assign(v.var_x.size(), 0.0);
  D.var_y.assign(v.var_y.size(), 0.0);
  D.groups = v.groups;
  D.fit_lo = fit_lo;
  D.fit_hi = fit_hi;
  double sx = 0, sxx = 0, sv = 0, sxv = 0, svy = 0, sxvy = 0;
  int nfit = 0;
  for (std::size_t q = 0; q < v.var_x.size(); ++q) {
    if (v.groups[q] == 0) continue;
    D.var_x[q] = v.var_x[q] / static_cast<double>(v.groups[q]);
    D.var_y[q] = v.var_y[q] / static_cast<double>(v.groups[q]);
    if (D.depth[q] < fit_lo || D.depth[q] > fit_hi) continue;
    sx += D.depth[q];
    sxx += D.depth[q] * D.depth[q];
    sv += D.var_x[q];
    sxv += D.depth[q] * D.var_x[q];
    svy += D.var_y[q];
    sxvy += D.depth[q] * D.var_y[q];
    ++nfit;
  }
  if (nfit >= 2) {
    D.D_x = 0.5 * (nfit * sxv - sx * sv) / (nfit * sxx - sx * sx);
    D.D_y = 0.5 * (nfit * sxvy - sx * svy) / (nfit * sxx - sx * sx);
  }
}

// u(c) over the depth window (depth = H - height above the base).
void drift_profile(AnalysisResult& r, const AnalysisOptions& opt) {
  const BinGrid& grid = r.grid;
  const double height = r.height;
  r.u_profile.coordinate.resize(static_cast<std::size_t>(grid.nc));
  r.u_profile.value.assign(static_cast<std::size_t>(grid.nc),
                           std::numeric_limits<double>::quiet_NaN());
  r.u_profile.stderr_.assign(static_cast<std::size_t>(grid.nc),
                             std::numeric_limits<double>::quiet_NaN());
  for (int i = 0; i < grid.nc; ++i) {
    r.u_profile.coordinate[static_cast<std::size_t>(i)] = grid.centre_c(i);
    double sdx = 0, sdz = 0;
    for (int k = 0; k < grid.nz; ++k) {
      const double depth = height - (grid.centre_z(k) - grid.z0);
      if (depth < opt.depth_window_lo * height || depth > opt.depth_window_hi * height) continue;
      const auto b = static_cast<std::size_t>(k * grid.nc + i);
      sdx += r.drift.sum_dx[b];
      sdz += r.drift.sum_dz[b];
    }
    if (sdz > 0) r.u_profile.value[static_cast<std::size_t>(i)] = sdx / sdz;
  }
}

}  // namespace

AnalysisResult analyse_states(const Experiment& e, const std::vector<std::string>& states,
                              const AnalysisOptions& opt) {
  if (states.empty()) throw std::runtime_error("no static state to analyse");
  AnalysisResult r = start_result(e, opt);
  const BinGrid& grid = r.grid;
  VarianceSums v;
  for (std::size_t sidx = 0; sidx < states.size(); ++sidx) {
    const ParticleState st = read_state(states[sidx]);  // one state in memory at a time
    if (!st.is_static && !opt.allow_not_static)
      throw std::runtime_error(states[sidx] + ": not a static state (" + st.message +
                               "); analyse it anyway with --allow-not-static");
    add_state(r, v, st, opt);
    r.states.push_back(states[sidx]);
    // the deposition snapshots beside the state, one at a time
    if (opt.flow)
      r.flow.add_realisation(std::filesystem::path(states[sidx]).parent_path().string());
  }
  // fill height H: top of the highest bin holding grains (from the merged sums)
  for (int k = 0; k < grid.nz; ++k)
    for (int i = 0; i < grid.nc; ++i)
      if (r.fields.particles[static_cast<std::size_t>(k * grid.nc + i)] > 0)
        r.height = (k + 1) * grid.dz;
  fit_diffusivity(r, v, opt);
  drift_profile(r, opt);
  // lines from seeds along the top, one per lateral bin; random-walk lines from the same seeds
  r.force_lines =
      trace_from_top(grid, r.fields.line_n, Fields::mean(r.fields.line_c, r.fields.line_n),
                     Fields::mean(r.fields.line_z, r.fields.line_n));
  r.rw_lines = trace_from_top(grid, r.fields.line_n, Fields::mean(r.fields.rw_c, r.fields.rw_n),
                              Fields::mean(r.fields.rw_z, r.fields.rw_n));
  return r;
}

std::vector<double> Surface::coordinate() const {
  std::vector<double> c(height_sum.size());
  for (std::size_t q = 0; q < c.size(); ++q) c[q] = (static_cast<double>(q) + 0.5) * bin;
  return c;
}

std::vector<double> Surface::height() const {
  std::vector<double> h(height_sum.size(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t q = 0; q < h.size(); ++q)
    if (states[q] > 0) h[q] = height_sum[q] / static_cast<double>(states[q]);
  return h;
}

double Surface::radius_at(double z) const {
  const auto h = height();
  const auto c = coordinate();
  for (std::size_t q = h.size(); q-- > 0;) {
    if (!(h[q] >= z)) continue;
    // the next bin outwards with grains is below z (or there is none: the pile's edge)
    for (std::size_t p = q + 1; p < h.size(); ++p)
      if (std::isfinite(h[p])) return c[q] + (h[q] - z) / (h[q] - h[p]) * (c[p] - c[q]);
    return c[q] + 0.5 * bin;
  }
  return 0.0;
}

namespace {

// The mean profiles of the closure's comparison layout (docs/CLOSURE.md) with their
// standard errors over the realisations.
struct ComparisonProfiles {
  Profile base_zz, base_cz, base_rw, wall, wall_rw, mean_zz;
};

ComparisonProfiles comparison_profiles(const AnalysisResult& r) {
  const auto& g = r.grid;
  std::vector<double> cc(static_cast<std::size_t>(g.nc)), area(static_cast<std::size_t>(g.nc));
  for (int i = 0; i < g.nc; ++i) {
    cc[static_cast<std::size_t>(i)] = g.centre_c(i);
    area[static_cast<std::size_t>(i)] = r.tractions.base_area(i, r.planar);
  }
  std::vector<double> zc(static_cast<std::size_t>(r.tractions.wall_nz)),
      warea(zc.size(), r.tractions.wall_area());
  for (std::size_t k = 0; k < zc.size(); ++k)
    zc[k] = (static_cast<double>(k) + 0.5) * r.tractions.wall_dz;
  ComparisonProfiles p;
  p.base_zz = mean_profile(r.base_zz, cc, area);
  p.base_cz = mean_profile(r.base_cz, cc, area);
  p.base_rw = mean_profile(r.base_rw, cc, area);
  p.wall = mean_profile(r.wall_xz, zc, warea);
  p.wall_rw = mean_profile(r.wall_rw, zc, warea);
  // cross-section mean of the coarse-grained sigma_zz at each height, its standard error
  // over the realisations
  std::vector<double> heights(static_cast<std::size_t>(g.nz)), layer_volume(heights.size(), 0.0);
  for (int k = 0; k < g.nz; ++k) {
    heights[static_cast<std::size_t>(k)] = g.centre_z(k) - g.z0;
    for (int i = 0; i < g.nc; ++i) layer_volume[static_cast<std::size_t>(k)] += g.volume(i);
  }
  p.mean_zz = mean_profile(r.layer_zz, heights, layer_volume);
  return p;
}

void write_header(io::h5::Group& root, const AnalysisResult& r, const AnalysisOptions& opt) {
  root.set_attribute("kind", "analysis");
  root.set_attribute("states", static_cast<std::int64_t>(r.states.size()));
  root.set_attribute("code_version", code_version());
  root.set_attribute(
      "units", "lengths d_p, forces m_p g, stresses m_p g / d_p^2 (2-D: per unit thickness d_p)");
  root.set_attribute(
      "sign_conventions",
      "compression positive; base sigma_xz/sigma_rz > 0 where the base pushes the grains "
      "inwards; wall_shear > 0 where the wall carries weight; heights above the base top");
  root.set_attribute("walk_force",
                     opt.network.walk_force == ForceChoice::total ? "total" : "normal");
  root.set_attribute("line_force",
                     opt.network.line_force == ForceChoice::total ? "total" : "normal");
  root.set_attribute("below",
                     "partner centre lower; a wall when its contact point is below the centre");
  root.set_attribute("bin", opt.bin);
  root.set_attribute("axisymmetric", r.grid.axisymmetric);
  root.set_attribute("height", r.height);
  const auto& g = r.grid;
  auto grid = root.create_group("grid");
  grid.set_attribute("c0", g.c0);
  grid.set_attribute("dc", g.dc);
  grid.set_attribute("nc", static_cast<std::int64_t>(g.nc));
  grid.set_attribute("z0", g.z0);
  grid.set_attribute("dz", g.dz);
  grid.set_attribute("nz", static_cast<std::int64_t>(g.nz));
  std::vector<double> cc, zz;
  for (int i = 0; i < g.nc; ++i) cc.push_back(g.centre_c(i));
  for (int k = 0; k < g.nz; ++k) zz.push_back(g.centre_z(k) - g.z0);
  grid.write("c", cc);
  grid.write("z", zz);
}

// /fields; returns the mean end of deposition (the flow's time origin).
double write_fields(io::h5::Group& root, const AnalysisResult& r) {
  auto fl = root.create_group("fields");
  const auto nc = static_cast<std::size_t>(r.grid.nc);
  auto per_state = [&](const std::vector<double>& v) {
    std::vector<double> o(v);
    for (auto& x : o) x /= std::max(1, r.fields.states);
    return o;
  };
  fl.write("force_line_c", Fields::mean(r.fields.line_c, r.fields.line_n), nc);
  fl.write("force_line_z", Fields::mean(r.fields.line_z, r.fields.line_n), nc);
  fl.write("force_line_count", r.fields.line_n, nc);
  fl.write("rw_line_c", Fields::mean(r.fields.rw_c, r.fields.rw_n), nc);
  fl.write("rw_line_z", Fields::mean(r.fields.rw_z, r.fields.rw_n), nc);
  fl.write("sigma_cc", per_state(r.fields.s_cc), nc);
  fl.write("sigma_cz", per_state(r.fields.s_cz), nc);
  fl.write("sigma_zz", per_state(r.fields.s_zz), nc);
  fl.write("fabric_cc", Fields::mean(r.fields.fab_cc, r.fields.contacts), nc);
  fl.write("fabric_cz", Fields::mean(r.fields.fab_cz, r.fields.contacts), nc);
  fl.write("fabric_zz", Fields::mean(r.fields.fab_zz, r.fields.contacts), nc);
  fl.write("coordination", Fields::mean(r.fields.particle_contacts, r.fields.particles), nc);
  fl.write("release_time", Fields::mean(r.fields.release, r.fields.released), nc);
  const double deposition_end = r.fields.deposition_end / std::max(1, r.fields.states);
  fl.set_attribute("deposition_end", deposition_end);
  auto sg = root.create_group("surface");
  sg.write("coordinate", r.surface.coordinate());
  sg.write("height", r.surface.height());
  sg.write("states", r.surface.states);
  sg.set_attribute("definition",
                   "mean over states of the highest sphere top per lateral bin (bin attribute), "
                   "smoothed over three bins; Cartesian folded to |x|; heights above the base");
  sg.set_attribute("bin", r.surface.bin);
  return deposition_end;
}

// A pile's cubic (eq. 2.7b) on every bin with walks in the depth window, s = c / R_z.
void write_cubic_fit(io::h5::Group& fits, const AnalysisResult& r, const AnalysisOptions& opt) {
  const DriftPoints pts = pile_drift_points(r, opt);
  try {
    const DriftFit fit = fit_drift("cubic", pts, [&](double z) { return r.surface.radius_at(z); });
    auto fg = fits.create_group("cubic");
    fg.write("params", fit.params);
    fg.set_attribute("rms", fit.rms);
    fg.set_attribute("points", static_cast<std::int64_t>(fit.points));
    std::vector<double> s, u, w;
    for (std::size_t q = 0; q < pts.c.size(); ++q) {
      const double Rz = r.surface.radius_at(pts.z[q]);
      if (!(Rz > 0)) continue;
      s.push_back(pts.c[q] / Rz);
      u.push_back(pts.u[q]);
      w.push_back(pts.weight[q]);
    }
    fg.write("s", s);
    fg.write("u", u);
    fg.write("weight", w);
    fg.set_attribute("scale", "R_z: radius of /surface at the bin's height");
  } catch (const std::runtime_error&) {
    // too few bins with walks
  }
}

// /drift with the least-squares fits of the forms of profile_forms (eqs. 2.7-2.9) to u_profile.
void write_drift(io::h5::Group& root, const AnalysisResult& r, const AnalysisOptions& opt) {
  const auto& g = r.grid;
  const auto nc = static_cast<std::size_t>(g.nc);
  auto drift = root.create_group("drift");
  drift.write("u", r.drift.u(), nc);
  drift.write("steps", r.drift.steps, nc);
  drift.write("u_profile_coordinate", r.u_profile.coordinate);
  drift.write("u_profile", r.u_profile.value);
  auto fits = drift.create_group("fits");
  const double R = std::max(1.0, g.c0 + g.nc * g.dc);
  if (r.pile) write_cubic_fit(fits, r, opt);
  for (const auto& form : profile_forms(g.axisymmetric)) {
    try {
      const DriftFit fit = fit_drift(form, r.u_profile.coordinate, r.u_profile.value, R);
      auto fg = fits.create_group(form);
      fg.write("params", fit.params);
      fg.set_attribute("rms", fit.rms);
      fg.set_attribute("points", static_cast<std::int64_t>(fit.points));
      fg.set_attribute("scale_R", R);
    } catch (const std::runtime_error&) {
      // too few points with walks for this form: no fit written
    }
  }
  fits.set_attribute("forms",
                     "linear: u = a c; sinh: u = A sinh(b c); power: u = A (r/R)^b; "
                     "exponential: u = A + B exp(b r); exponential_axis: u = a r + B (exp(b r) "
                     "- 1); cubic (piles, eq. 2.7b): u = a s + "
                     "b s^2 + c s^3, s = r / R_z (2-D: |x|, u folded); params in that order");
  drift.set_attribute("depth_window", std::to_string(opt.depth_window_lo) + " H .. " +
                                          std::to_string(opt.depth_window_hi) + " H");
}

void write_diffusivity_and_balance(io::h5::Group& root, const AnalysisResult& r) {
  auto dif = root.create_group("diffusivity");
  dif.write("depth", r.diffusivity.depth);
  dif.write("var_x", r.diffusivity.var_x);
  dif.write("var_y", r.diffusivity.var_y);
  dif.write("groups", r.diffusivity.groups);
  dif.set_attribute("D_x", r.diffusivity.D_x);
  dif.set_attribute("D_y", r.diffusivity.D_y);
  dif.set_attribute("fit_lo", r.diffusivity.fit_lo);
  dif.set_attribute("fit_hi", r.diffusivity.fit_hi);
  auto bal = root.create_group("balance");
  bal.write("dem_error", r.balance_error);
  bal.write("residual_fraction", r.residual_fraction);
  bal.write("walk_conservation", r.walk_conservation);
  bal.write("stranded_fraction", r.stranded_fraction);
}

// The comparison profiles by name, in the order they are written.
std::vector<std::pair<std::string, const Profile*>> named(const ComparisonProfiles& p) {
  return {{"base_sigma_zz", &p.base_zz},    {"base_sigma_xz", &p.base_cz},
          {"base_sigma_zz_rw", &p.base_rw}, {"wall_shear", &p.wall},
          {"wall_shear_rw", &p.wall_rw},    {"mean_sigma_zz", &p.mean_zz}};
}

// CSV beside the HDF5 file, in the comparison layout, and the walks' variance against
// depth, from which D is fitted (Appendix E).
void write_csv(const std::string& path, const AnalysisResult& r,
               const ComparisonProfiles& profiles) {
  const std::string prefix = path.substr(
      0, path.size() - (path.size() > 3 && path.compare(path.size() - 3, 3, ".h5") == 0 ? 3 : 0));
  for (const auto& [name, p] : named(profiles)) {
    std::ostringstream o;
    o.precision(12);
    o << "quantity,coordinate,value,stderr\n";
    for (std::size_t q = 0; q < p->coordinate.size(); ++q) {
      o << name << "," << p->coordinate[q] << "," << p->value[q] << ",";
      if (q < p->stderr_.size() && std::isfinite(p->stderr_[q])) o << p->stderr_[q];
      o << "\n";
    }
    io::write_text_atomically(prefix + "_" + name + ".csv", o.str());
  }
  std::ostringstream o;
  o.precision(12);
  o << "depth,var_x,var_y,groups\n";
  const auto& D = r.diffusivity;
  for (std::size_t q = 0; q < D.depth.size(); ++q)
    o << D.depth[q] << "," << D.var_x[q] << "," << D.var_y[q] << "," << D.groups[q] << "\n";
  io::write_text_atomically(prefix + "_diffusivity.csv", o.str());
}

}  // namespace

void write_analysis(const std::string& path, const AnalysisResult& r, const AnalysisOptions& opt) {
  const ComparisonProfiles profiles = comparison_profiles(r);
  io::write_atomically(path, [&](const std::string& tmp) {
    io::h5::Lock lock;
    io::h5::File f = io::h5::File::create(tmp);
    auto& root = f.root();
    write_header(root, r, opt);
    const double deposition_end = write_fields(root, r);
    write_drift(root, r, opt);
    write_diffusivity_and_balance(root, r);
    auto lines = root.create_group("lines");
    write_lines(lines, "force", r.force_lines, r.grid.z0);
    write_lines(lines, "random_walk", r.rw_lines, r.grid.z0);
    if (!r.flow.empty()) write_flow(root, r.flow, opt.dense, deposition_end);
    // the closure's comparison layout (docs/CLOSURE.md)
    for (const auto& [name, p] : named(profiles)) {
      auto gr = root.create_group(name);
      gr.write("coordinate", p->coordinate);
      gr.write("value", p->value);
      if (!p->stderr_.empty()) gr.write("stderr", p->stderr_);
    }
    f.close();
  });
  write_csv(path, r, profiles);
}

}  // namespace forceline::ensemble::reducers
