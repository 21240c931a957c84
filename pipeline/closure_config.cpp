#include "pipeline/closure_config.hpp"

#include "pipeline/drift_expression.hpp"
#include "pipeline/geometry.hpp"

namespace forceline::pipeline {

namespace {

closure::Geometry closure_geometry(const ensemble::Experiment& e, const SurfaceResult& s,
                                   double wall_alpha) {
  using closure::Coordinates;
  const double R = lateral_extent(e);
  if (e.geometry == ensemble::Geometry::pile) {
    const SurfaceLine l = closure_surface(s, R, true);
    return closure::Geometry::surface_pile(
        e.planar ? Coordinates::cartesian : Coordinates::axisymmetric, l.x, l.h);
  }
  if (e.geometry == ensemble::Geometry::cylindrical_silo) {
    const SurfaceLine l = closure_surface(s, R, false);
    return closure::Geometry::surface_inward_silo(l.x, l.h, wall_alpha);
  }
  return closure::Geometry::silo(Coordinates::cartesian, R, s.fill_height, wall_alpha, true);
}

}  // namespace

closure::ClosureConfig closure_config(const ensemble::Experiment& e, const SurfaceResult& s,
                                      const ensemble::reducers::DriftFit& fit, double D,
                                      double wall_alpha) {
  closure::ClosureConfig c;
  c.name = "closure";
  c.description = "built by forceline pipeline from the ensemble of " + e.name +
                  ": measured free surface, fitted drift (" + fit.form +
                  "), measured D, rho g = mean weight of the grains / volume under the surface";
  c.problem.geometry = closure_geometry(e, s, wall_alpha);
  c.problem.drift = closure::Field::expression(drift_expression(fit));
  c.problem.diffusivity = closure::Field::constant(D);
  c.problem.rho_g = s.rho_g;
  return c;
}

}  // namespace forceline::pipeline
