#include "ensemble/reducers/flow.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numeric>

#include "ensemble/state_file.hpp"

namespace forceline::ensemble::reducers {

FlowFields::FlowFields(const BinGrid& g) : grid(g) {
  for (auto* v : sums(*this)) v->assign(g.size(), 0.0);
}

void FlowFields::add(const ContactNetwork& n, ForceChoice line_force, double t) {
  add_force_lines(n, incidence(n), grid, line_force, line_c, line_z, line_n);
  std::vector<double> m_here(grid.size(), 0.0), pc_here(grid.size(), 0.0),
      pz_here(grid.size(), 0.0);
  for (std::size_t i = 0; i < n.particles(); ++i) {
    if (n.frozen[i]) continue;
    const long bin = grid.index(grid.lateral(n.x[i], n.y[i]), n.z[i]);
    if (bin < 0) continue;
    const auto b = static_cast<std::size_t>(bin);
    double ex, ey;
    grid.lateral_axis(n.x[i], n.y[i], ex, ey);
    const double m = n.mass[i], r = n.radius[i];
    const double vc = n.vx[i] * ex + n.vy[i] * ey;
    mass[b] += m;
    mom_c[b] += m * vc;
    mom_z[b] += m * n.vz[i];
    mass_sq[b] += m * m;
    mom_sq[b] += m * (vc * vc + n.vz[i] * n.vz[i]);
    m_here[b] += m;
    pc_here[b] += m * vc;
    pz_here[b] += m * n.vz[i];
    particles[b] += 1;
    speed[b] += std::sqrt(n.vx[i] * n.vx[i] + n.vy[i] * n.vy[i] + n.vz[i] * n.vz[i]);
    solid[b] += n.planar ? M_PI * r * r : 4.0 / 3.0 * M_PI * r * r * r;  // 2-D: disk area
    if (n.release_time[i] >= 0) {
      release[b] += n.release_time[i];
      released[b] += 1;
    }
  }
  for (std::size_t b = 0; b < m_here.size(); ++b) {  // this realisation's bin means
    if (!(m_here[b] > 0)) continue;
    const double vc = pc_here[b] / m_here[b], vz = pz_here[b] / m_here[b];
    real_c[b] += vc;
    real_z[b] += vz;
    real_sq[b] += vc * vc + vz * vz;
    reals[b] += 1;
  }
  ++states;
  time += t;
}

void FlowFields::merge(const FlowFields& o) {
  const auto mine = sums(*this);
  const auto theirs = sums(o);
  for (std::size_t k = 0; k < mine.size(); ++k) add_sums(*mine[k], *theirs[k]);
  states += o.states;
  time += o.time;
  paired += o.paired;
  interval += o.interval;
}

std::vector<double> FlowFields::solid_fraction() const {
  std::vector<double> f(solid.size(), 0.0);
  if (states == 0) return f;
  for (std::size_t b = 0; b < f.size(); ++b)
    f[b] =
        solid[b] / (states * grid.volume(static_cast<int>(b % static_cast<std::size_t>(grid.nc))));
  return f;
}

std::vector<double> FlowFields::velocity_stderr() const {
  std::vector<double> se(mass.size(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t b = 0; b < se.size(); ++b) {
    if (reals[b] >= 2) {  // sample variance of the realisations' means, over their count
      const double k = reals[b], mc = real_c[b] / k, mz = real_z[b] / k;
      se[b] = std::sqrt(std::max(0.0, real_sq[b] / k - mc * mc - mz * mz) * k / (k - 1) / k);
      continue;
    }
    if (particles[b] < 2) continue;
    const double vc = mom_c[b] / mass[b], vz = mom_z[b] / mass[b];
    const double var = std::max(0.0, mom_sq[b] / mass[b] - vc * vc - vz * vz);
    se[b] = std::sqrt(var * mass_sq[b]) / mass[b];
  }
  return se;
}

GrainPositions grain_positions(const ContactNetwork& n, double t) {
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < n.particles(); ++i)
    if (!n.frozen[i]) order.push_back(i);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return n.id[a] < n.id[b]; });
  GrainPositions p;
  p.time = t;
  for (const auto i : order) {
    p.id.push_back(n.id[i]);
    p.x.push_back(n.x[i]);
    p.y.push_back(n.y[i]);
    p.z.push_back(n.z[i]);
  }
  return p;
}

void add_displacement(FlowFields& f, const GrainPositions& before, const ContactNetwork& after,
                      double t_after, const core::Box& box) {
  const auto& g = f.grid;
  for (std::size_t i = 0; i < after.particles(); ++i) {
    if (after.frozen[i]) continue;
    const auto it = std::lower_bound(before.id.begin(), before.id.end(), after.id[i]);
    if (it == before.id.end() || *it != after.id[i]) continue;  // inserted since
    const auto q = static_cast<std::size_t>(it - before.id.begin());
    double d[3] = {after.x[i] - before.x[q], after.y[i] - before.y[q], after.z[i] - before.z[q]};
    for (int a = 0; a < 3; ++a)
      if (box.periodic[static_cast<std::size_t>(a)])
        d[a] -= box.length(a) * std::round(d[a] / box.length(a));
    const long bin = g.index(g.lateral(before.x[q], before.y[q]), before.z[q]);
    if (bin < 0) continue;
    f.displacement[static_cast<std::size_t>(bin)] +=
        std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    f.displaced[static_cast<std::size_t>(bin)] += 1;
  }
  ++f.paired;
  f.interval += t_after - before.time;
}

Flow::Flow(const BinGrid& g, const Experiment& e, ForceChoice lf)
    : grid(g), every(e.snapshot_every), times(e.snapshot_times), line_force(lf) {}

double Flow::requested_time(std::size_t index) const {
  if (every > 0) return static_cast<double>(index + 1) * every;  // as the runner's clock
  return index < times.size() ? times[index] : std::numeric_limits<double>::quiet_NaN();
}

std::vector<std::pair<std::int64_t, std::string>> snapshot_files(const std::string& dir) {
  namespace fs = std::filesystem;
  std::vector<std::pair<std::int64_t, std::string>> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    long long idx = -1;
    char tail[8] = {0};
    if (std::sscanf(name.c_str(), "snapshot_%lld.%7s", &idx, tail) == 2 &&
        std::string(tail) == "h5" && idx >= 0 && entry.is_regular_file())
      out.emplace_back(idx, entry.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::size_t Flow::add_realisation(const std::string& dir) {
  const auto files = snapshot_files(dir);
  auto merge_into = [&](std::int64_t idx, const FlowFields& f) {
    while (snapshots.size() <= static_cast<std::size_t>(idx)) snapshots.emplace_back(grid);
    snapshots[static_cast<std::size_t>(idx)].merge(f);
  };
  std::vector<FlowFields> prev;  // this realisation's sums of the previous snapshot (0 or 1)
  GrainPositions prev_pos;
  std::int64_t prev_index = -1;
  for (const auto& [idx, path] : files) {
    FlowFields fs(grid);
    ContactNetwork n;
    core::Box box;
    double t;
    {
      const ParticleState st = read_state(path);  // one snapshot in memory at a time
      n = network_from_state(st);
      box = st.box;
      t = st.time;
    }
    fs.add(n, line_force, t);
    if (!prev.empty()) {
      if (idx == prev_index + 1) add_displacement(prev.front(), prev_pos, n, t, box);
      merge_into(prev_index, prev.front());
      prev.clear();
    }
    prev.push_back(std::move(fs));
    prev_pos = grain_positions(n, t);
    prev_index = idx;
  }
  if (!prev.empty()) merge_into(prev_index, prev.front());
  return files.size();
}

void Flow::merge(const Flow& o) {
  for (std::size_t s = 0; s < o.snapshots.size(); ++s) {
    while (snapshots.size() <= s) snapshots.emplace_back(grid);
    snapshots[s].merge(o.snapshots[s]);
  }
}

bool Flow::empty() const {
  return std::none_of(snapshots.begin(), snapshots.end(),
                      [](const FlowFields& f) { return f.states > 0; });
}

std::vector<Line> streamlines(const BinGrid& g, const std::vector<double>& vc,
                              const std::vector<double>& vz, int max_steps) {
  std::vector<double> back_c(vc), back_z(vz);
  for (auto& v : back_c) v = -v;
  for (auto& v : back_z) v = -v;
  std::vector<unsigned char> taken(g.size(), 0);
  auto bin_of = [&](const std::pair<double, double>& p) {
    const int i = std::clamp(static_cast<int>(std::floor((p.first - g.c0) / g.dc)), 0, g.nc - 1);
    const int k = std::clamp(static_cast<int>(std::floor((p.second - g.z0) / g.dz)), 0, g.nz - 1);
    return static_cast<std::size_t>(k) * static_cast<std::size_t>(g.nc) +
           static_cast<std::size_t>(i);
  };
  // the part of a traced line before it enters a bin another line has taken
  auto until_taken = [&](Line l) {
    for (std::size_t q = 1; q < l.size(); ++q)
      if (taken[bin_of(l[q])]) {
        l.resize(q);
        break;
      }
    return l;
  };
  std::vector<Line> lines;
  for (int k = g.nz - 1; k >= 0; --k)
    for (int i = 0; i < g.nc; ++i) {
      const auto b = static_cast<std::size_t>(k * g.nc + i);
      if (taken[b] || std::isnan(vc[b]) || std::isnan(vz[b])) continue;
      const Line fwd =
          until_taken(trace_line(g, vc, vz, g.centre_c(i), g.centre_z(k), 0.25, max_steps, false));
      Line line = until_taken(
          trace_line(g, back_c, back_z, g.centre_c(i), g.centre_z(k), 0.25, max_steps, false));
      std::reverse(line.begin(), line.end());
      line.insert(line.end(), fwd.begin() + 1, fwd.end());
      for (const auto& p : line) taken[bin_of(p)] = 1;
      taken[b] = 1;
      if (line.size() > 1) lines.push_back(std::move(line));
    }
  return lines;
}

FlowLines flow_lines(const FlowFields& f, double dense) {
  const auto& g = f.grid;
  const auto sf = f.solid_fraction();
  std::vector<double> mask(sf.size(), 0.0);
  for (std::size_t b = 0; b < sf.size(); ++b) mask[b] = sf[b] >= dense ? 1.0 : 0.0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto masked = [&](std::vector<double> v) {
    for (std::size_t b = 0; b < v.size(); ++b)
      if (mask[b] == 0) v[b] = nan;
    return v;
  };
  // no line longer than twice the grid's height plus width (a stagnant, noisy region could
  // otherwise hold a streamline circling until max_steps)
  const int max_steps = static_cast<int>(2 * (g.nz * g.dz + g.nc * g.dc) / 0.25);
  FlowLines l;
  auto vc = masked(f.velocity_c()), vz = masked(f.velocity_z());
  const auto se = f.velocity_stderr();
  for (std::size_t b = 0; b < vc.size(); ++b)
    if (!(std::hypot(vc[b], vz[b]) > 2 * se[b])) vc[b] = vz[b] = nan;
  l.streamlines = streamlines(g, vc, vz, max_steps);
  std::vector<double> count = f.line_n;
  for (std::size_t b = 0; b < count.size(); ++b) count[b] *= mask[b];
  l.force_lines = trace_from_top(g, count, masked(Fields::mean(f.line_c, f.line_n)),
                                 masked(Fields::mean(f.line_z, f.line_n)), max_steps, true);
  return l;
}

void write_lines(io::h5::Group& parent, const std::string& name, const std::vector<Line>& lines,
                 double z0) {
  auto gr = parent.create_group(name);
  for (std::size_t q = 0; q < lines.size(); ++q) {
    std::vector<double> xy;
    for (const auto& p : lines[q]) {
      xy.push_back(p.first);
      xy.push_back(p.second - z0);
    }
    gr.write(std::to_string(q), xy, 2);
  }
}

void write_flow(io::h5::Group& root, const Flow& flow, double dense, double deposition_end) {
  auto fg = root.create_group("flow");
  const auto nc = static_cast<std::size_t>(flow.grid.nc);
  std::int64_t written = 0;
  for (std::size_t s = 0; s < flow.snapshots.size(); ++s) {
    const FlowFields& f = flow.snapshots[s];
    if (f.states == 0) continue;
    char name[24];
    std::snprintf(name, sizeof name, "%04zu", s);
    auto g = fg.create_group(name);
    g.set_attribute("index", static_cast<std::int64_t>(s));
    g.set_attribute("time", f.time / f.states);
    g.set_attribute("requested_time", flow.requested_time(s));
    g.set_attribute("states", static_cast<std::int64_t>(f.states));
    g.set_attribute("paired", static_cast<std::int64_t>(f.paired));
    g.set_attribute("interval", f.paired > 0 ? f.interval / f.paired
                                             : std::numeric_limits<double>::quiet_NaN());
    std::vector<double> grains(f.particles);
    for (auto& x : grains) x /= f.states;
    g.write("velocity_c", f.velocity_c(), nc);
    g.write("velocity_z", f.velocity_z(), nc);
    g.write("velocity_stderr", f.velocity_stderr(), nc);
    g.write("speed", Fields::mean(f.speed, f.particles), nc);
    if (f.paired > 0) g.write("displacement", Fields::mean(f.displacement, f.displaced), nc);
    g.write("solid_fraction", f.solid_fraction(), nc);
    g.write("grains", grains, nc);
    g.write("release_time", Fields::mean(f.release, f.released), nc);
    g.write("force_line_c", Fields::mean(f.line_c, f.line_n), nc);
    g.write("force_line_z", Fields::mean(f.line_z, f.line_n), nc);
    g.write("force_line_count", f.line_n, nc);
    const FlowLines lines = flow_lines(f, dense);
    write_lines(g, "streamlines", lines.streamlines, flow.grid.z0);
    write_lines(g, "force_lines", lines.force_lines, flow.grid.z0);
    ++written;
  }
  fg.set_attribute("snapshots", written);
  fg.set_attribute("dense_fraction", dense);
  fg.set_attribute("deposition_end", deposition_end);
  fg.set_attribute("velocity",
                   "mass-weighted mean over grains with centres in the bin; "
                   "c = v . e_r (toroidal bins) or v_x");
  fg.set_attribute("displacement",
                   "mean |x(next snapshot) - x(this one)| of the grains in "
                   "both, binned where they are at this one; interval "
                   "= mean t(next) - t(this)");
}

}  // namespace forceline::ensemble::reducers
