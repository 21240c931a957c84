#pragma once
// The surface stage: the ensemble-mean free surface of the states, the surface the closure
// integrates under, and the weight density rho g = mean weight / volume under it.
#include <string>
#include <vector>

#include "ensemble/experiment.hpp"

namespace forceline::pipeline {

struct SurfaceResult {
  std::vector<double> coord, height;  // mean free surface (bins of 1 d_p from the axis)
  double weight = 0;                  // mean weight of the mobile grains, m_p g
  double volume = 0;                  // under the closure's surface (3-D: whole; 2-D: per d_p)
  double rho_g = 0;                   // weight / volume
  double fill_height = 0;             // silos: mean surface height
};

struct SurfaceLine {
  std::vector<double> x, h;
};

// Integral of 2 pi r h(r) (axisymmetric) or 2 h(x) (symmetric Cartesian, both halves) over
// the piecewise-linear surface: Simpson per segment, exact for these quadratics.
double volume_under(const std::vector<double>& x, const std::vector<double>& h, bool axisym);

// The surface as the closure takes it: x from 0 (the axis) to the rim R, heights made
// strictly monotone (decreasing for a pile, increasing for an inward silo) by at most 1e-3
// d_p per point where the measured surface is flat or noisy.
SurfaceLine closure_surface(const SurfaceResult& s, double R, bool decreasing);

// Reads the states one at a time; throws when fewer than 2 bins are shared by every state.
SurfaceResult measure_surface(const ensemble::Experiment& e,
                              const std::vector<std::string>& states);

// DIR/free_surface.csv: coordinate,height.
void write_free_surface(const std::string& path, const SurfaceResult& s);

}  // namespace forceline::pipeline
