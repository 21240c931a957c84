#pragma once
// What an experiment's geometry is, as the pipeline's stages ask it: the closure's
// coordinates and lateral extent, the kind of pile, the walls, and the paper's form of the
// drift for it (eqs. 2.7-2.9).
#include <string>

#include "ensemble/experiment.hpp"
#include "ensemble/reducers/drift_fits.hpp"

namespace forceline::pipeline {

bool axisymmetric(const ensemble::Experiment& e);  // a 3-D pile or a cylindrical silo
// A cylindrical silo's own wall: the cylinder without a lower end (a lifted tube has one).
const core::Wall* outer_cylinder(const ensemble::Experiment& e);
// The deletion radius of a pile, the side walls' inner planes of a silo, the outer cylinder
// of a cylindrical silo.
double lateral_extent(const ensemble::Experiment& e);
// A pile is "funnel" when the deposition region is narrow against the pile (R_d < R / 2).
bool funnel_pile(const ensemble::Experiment& e);
bool smooth_side_walls(const ensemble::Experiment& e);      // frictionless planes at x, no bumps
std::string drift_form_for(const ensemble::Experiment& e);  // eqs. 2.7-2.9

// The closure's condition at a silo's side walls, eq. 2.6: alpha = -D dsigma_zz/dx / (u
// sigma_zz) there, so the wall carries sigma_xz = (1 + alpha) u sigma_zz. Frictionless walls:
// alpha = -1 (no shear). Frictional walls: the paper's alpha = 0 (no diffusive flux), unless
// the fitted drift at the wall points away from it: then alpha = 0 would have the wall pull
// the grains down (sigma_xz < 0), and alpha = -1, the least it can carry, is taken.
// `override_alpha` (finite: --wall-alpha) wins. Piles have no side walls: alpha is unused.
struct WallCondition {
  double alpha = 0;
  std::string reason;
};

WallCondition wall_condition_for(const ensemble::Experiment& e,
                                 const ensemble::reducers::DriftFit& fit, double override_alpha);

}  // namespace forceline::pipeline
