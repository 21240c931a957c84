#include "pipeline/surface_stage.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>

#include "ensemble/measures.hpp"
#include "ensemble/state_file.hpp"
#include "io/atomic_write.hpp"
#include "pipeline/geometry.hpp"

namespace forceline::pipeline {

double volume_under(const std::vector<double>& x, const std::vector<double>& h, bool axisym) {
  double v = 0;
  auto f = [&](double r, double hh) { return axisym ? 2 * M_PI * r * hh : 2 * hh; };
  for (std::size_t k = 0; k + 1 < x.size(); ++k) {
    const double a = x[k], b = x[k + 1], m = 0.5 * (a + b), hm = 0.5 * (h[k] + h[k + 1]);
    v += (b - a) / 6 * (f(a, h[k]) + 4 * f(m, hm) + f(b, h[k + 1]));
  }
  return v;
}

SurfaceLine closure_surface(const SurfaceResult& s, double R, bool decreasing) {
  SurfaceLine l{{0.0}, {s.height.front()}};
  for (std::size_t k = 0; k < s.coord.size(); ++k) {
    if (s.coord[k] <= 0 || s.coord[k] >= R) continue;
    l.x.push_back(s.coord[k]);
    l.h.push_back(s.height[k]);
  }
  l.x.push_back(R);
  l.h.push_back(s.height.back());
  for (std::size_t k = 1; k < l.h.size(); ++k)
    l.h[k] = decreasing ? std::min(l.h[k], l.h[k - 1] - 1e-3) : std::max(l.h[k], l.h[k - 1] + 1e-3);
  return l;
}

SurfaceResult measure_surface(const ensemble::Experiment& e,
                              const std::vector<std::string>& states) {
  const bool axisym = axisymmetric(e);
  const double R = lateral_extent(e);
  const double base = e.base ? e.base->top : 0.0;
  double gravity = 1.0;
  if (e.source.contains("gravity")) gravity = -e.source["gravity"][2].get<double>();
  std::map<long, std::pair<double, int>> bins;  // bin -> (sum of heights, states)
  double weight = 0;
  for (const auto& path : states) {
    const ensemble::ParticleState st = ensemble::read_state(path);
    const auto& p = st.particles;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (!(p.flags[i] & core::kFrozen)) weight += p.mass[i] * gravity;
    for (const auto& sp : ensemble::free_surface(p, axisym, e.axis_x, e.axis_y, R, 1.0, true)) {
      auto& b = bins[std::lround(std::floor(sp.coord))];
      b.first += sp.height - base;
      b.second += 1;
    }
  }
  SurfaceResult s;
  const int n = static_cast<int>(states.size());
  s.weight = weight / n;
  for (const auto& [k, b] : bins)
    if (b.second == n) {  // bins every state reaches
      s.coord.push_back(static_cast<double>(k) + 0.5);
      s.height.push_back(b.first / n);
    }
  if (s.coord.size() < 2)
    throw std::runtime_error("free surface: fewer than 2 bins shared by every state");
  if (e.geometry == ensemble::Geometry::pile ||
      e.geometry == ensemble::Geometry::cylindrical_silo) {
    const SurfaceLine l = closure_surface(s, R, e.geometry == ensemble::Geometry::pile);
    s.volume = volume_under(l.x, l.h, axisym);  // 2-D: per unit thickness d_p
  } else {
    double sum = 0;
    for (double h : s.height) sum += h;
    s.fill_height = sum / static_cast<double>(s.height.size());
    const double width = 2 * R;
    const double depth = e.planar ? 1.0 : e.model.box.length(1);
    s.volume = width * s.fill_height * depth;
  }
  s.rho_g = s.weight / s.volume;
  return s;
}

void write_free_surface(const std::string& path, const SurfaceResult& s) {
  std::ostringstream csv;
  csv.precision(12);
  csv << "coordinate,height\n";
  for (std::size_t k = 0; k < s.coord.size(); ++k) csv << s.coord[k] << "," << s.height[k] << "\n";
  io::write_text_atomically(path, csv.str());
}

}  // namespace forceline::pipeline
