#include "ensemble/reducers/drift.hpp"

#include <cmath>
#include <limits>

namespace forceline::ensemble::reducers {

void DriftField::add(const Walks& w) {
  for (std::size_t k = 0; k < w.walks(); ++k) {
    for (auto v = w.offsets[k]; v + 1 < w.offsets[k + 1]; ++v) {
      const auto a = static_cast<std::size_t>(v), b = a + 1;
      const double dz = w.z[a] - w.z[b];
      double dx;
      if (grid.axisymmetric) {
        const double rx = w.x[a] - grid.axis_x, ry = w.y[a] - grid.axis_y;
        const double r = std::hypot(rx, ry);
        dx = r > 0 ? ((w.x[b] - w.x[a]) * rx + (w.y[b] - w.y[a]) * ry) / r : 0.0;
      } else {
        dx = w.x[b] - w.x[a];
      }
      const long bin = grid.index(grid.lateral(w.x[a], w.y[a]), w.z[a]);
      if (bin < 0) continue;
      sum_dx[static_cast<std::size_t>(bin)] += dx;
      sum_dz[static_cast<std::size_t>(bin)] += dz;
      ++steps[static_cast<std::size_t>(bin)];
    }
  }
}

void DriftField::merge(const DriftField& o) {
  for (std::size_t b = 0; b < sum_dx.size(); ++b) {
    sum_dx[b] += o.sum_dx[b];
    sum_dz[b] += o.sum_dz[b];
    steps[b] += o.steps[b];
  }
}

std::vector<double> DriftField::u() const {
  std::vector<double> out(sum_dx.size(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t b = 0; b < out.size(); ++b)
    if (steps[b] > 0 && sum_dz[b] > 0) out[b] = sum_dx[b] / sum_dz[b];
  return out;
}

namespace {
// Position of walk k at height z (linear along the path); false if it never got there.
bool at_height(const Walks& w, std::size_t k, double z, double& x, double& y) {
  for (auto v = w.offsets[k]; v + 1 < w.offsets[k + 1]; ++v) {
    const auto a = static_cast<std::size_t>(v), b = a + 1;
    if (w.z[a] >= z && w.z[b] <= z) {
      const double t = w.z[a] > w.z[b] ? (w.z[a] - z) / (w.z[a] - w.z[b]) : 0.0;
      x = w.x[a] + t * (w.x[b] - w.x[a]);
      y = w.y[a] + t * (w.y[b] - w.y[a]);
      return true;
    }
  }
  return false;
}
}  // namespace

Diffusivity diffusivity(const Walks& w, int per_start, double depth_step, double max_depth,
                        double fit_lo, double fit_hi) {
  Diffusivity d;
  const auto nd = static_cast<std::size_t>(std::floor(max_depth / depth_step));
  d.depth.resize(nd);
  d.var_x.assign(nd, 0.0);
  d.var_y.assign(nd, 0.0);
  d.groups.assign(nd, 0);
  for (std::size_t q = 0; q < nd; ++q) d.depth[q] = (static_cast<double>(q) + 1) * depth_step;
  const std::size_t ngroups = w.walks() / static_cast<std::size_t>(per_start);
  std::vector<double> xs, ys;
  for (std::size_t g = 0; g < ngroups; ++g) {
    const std::size_t k0 = g * static_cast<std::size_t>(per_start);
    const double z_start = w.z[static_cast<std::size_t>(w.offsets[k0])];
    for (std::size_t q = 0; q < nd; ++q) {
      xs.clear();
      ys.clear();
      for (std::size_t k = k0; k < k0 + static_cast<std::size_t>(per_start); ++k) {
        double x, y;
        if (at_height(w, k, z_start - d.depth[q], x, y)) {
          xs.push_back(x);
          ys.push_back(y);
        }
      }
      // all walks of the group must reach the depth: a partial group biases the variance
      if (xs.size() != static_cast<std::size_t>(per_start) || per_start < 2) continue;
      double mx = 0, my = 0;
      for (std::size_t m = 0; m < xs.size(); ++m) {
        mx += xs[m];
        my += ys[m];
      }
      mx /= static_cast<double>(xs.size());
      my /= static_cast<double>(xs.size());
      double vx = 0, vy = 0;
      for (std::size_t m = 0; m < xs.size(); ++m) {
        vx += (xs[m] - mx) * (xs[m] - mx);
        vy += (ys[m] - my) * (ys[m] - my);
      }
      // unbiased variance of the group about its own mean
      d.var_x[q] += vx / static_cast<double>(xs.size() - 1);
      d.var_y[q] += vy / static_cast<double>(xs.size() - 1);
      ++d.groups[q];
    }
  }
  double sx = 0, sxx = 0, svx = 0, svy = 0, sxvx = 0, sxvy = 0;
  int n = 0;
  for (std::size_t q = 0; q < nd; ++q) {
    if (d.groups[q] == 0) continue;
    d.var_x[q] /= static_cast<double>(d.groups[q]);
    d.var_y[q] /= static_cast<double>(d.groups[q]);
    if (d.depth[q] < fit_lo || d.depth[q] > fit_hi) continue;
    sx += d.depth[q];
    sxx += d.depth[q] * d.depth[q];
    svx += d.var_x[q];
    svy += d.var_y[q];
    sxvx += d.depth[q] * d.var_x[q];
    sxvy += d.depth[q] * d.var_y[q];
    ++n;
  }
  d.fit_lo = fit_lo;
  d.fit_hi = fit_hi;
  if (n >= 2) {
    const double den = n * sxx - sx * sx;
    d.D_x = 0.5 * (n * sxvx - sx * svx) / den;
    d.D_y = 0.5 * (n * sxvy - sx * svy) / den;
  }
  return d;
}

}  // namespace forceline::ensemble::reducers
