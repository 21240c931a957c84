#pragma once
// One closure problem: eq. 2.4 with the closure 2.5, integrated in depth z over a Geometry,
// with a drift field u (eqs. 2.7-2.9 or any Field), a diffusivity D and the body force rho g.
#include <functional>
#include <string>

#include "closure/field.hpp"
#include "closure/geometry.hpp"

namespace forceline::closure {

// Backward Euler is first order in z and keeps sigma_zz >= 0 for any step (the step matrix
// is an M-matrix); Crank-Nicolson is second order and positive only for steps below about
// 2 * (cell measure) / (flux coefficients); `startup_steps` backward-Euler steps first damp
// the non-smooth start (Rannacher's remedy).
enum class DepthScheme { backward_euler, crank_nicolson };

struct Problem {
  Geometry geometry;
  Field drift;                                // u_x or u_r, d_p per unit depth
  Field diffusivity = Field::constant(1.41);  // D, d_p (the paper's value for every case)
  double rho_g = 1.0;                         // bulk weight density, stress units per d_p
  int lateral_cells = 200;
  int depth_steps = 1000;
  DepthScheme scheme = DepthScheme::crank_nicolson;
  int startup_steps = 2;
  double z_start = 0.0;  // the depth the integration starts at (0: the free surface)
  // sigma_zz at z_start (a surcharge or an analytic solution); empty: none (zero).
  std::function<double(double x)> initial;
  int store_every = 1;  // keep every n-th depth level (the base level is always kept)

  // Throws std::invalid_argument naming the offending parameter.
  void validate() const;
};

const char* to_string(DepthScheme s);

}  // namespace forceline::closure
