#include "pipeline/geometry.hpp"

#include <cmath>
#include <cstdio>

#include "closure/expression.hpp"
#include "pipeline/drift_expression.hpp"

namespace forceline::pipeline {

bool axisymmetric(const ensemble::Experiment& e) {
  return (e.geometry == ensemble::Geometry::pile && !e.planar) ||
         e.geometry == ensemble::Geometry::cylindrical_silo;
}

const core::Wall* outer_cylinder(const ensemble::Experiment& e) {
  for (const auto& w : e.model.walls)
    if (w.kind == core::WallKind::cylinder && !std::isfinite(w.zlo)) return &w;
  return nullptr;
}

double lateral_extent(const ensemble::Experiment& e) {
  if (e.deletion && e.deletion->radial) return e.deletion->radius;
  if (!e.side_walls.empty()) return std::fabs(e.side_walls.front().inner - e.axis_x);
  if (const auto* c = outer_cylinder(e)) return c->radius;
  for (const auto& w : e.model.walls)
    if (w.kind == core::WallKind::plane && w.axis == 0) return std::fabs(w.position - e.axis_x);
  return 0.5 * e.model.box.length(0);
}

bool funnel_pile(const ensemble::Experiment& e) {
  const auto& r = e.deposition.region;
  const double half = r.shape == core::RegionShape::cuboid ? 0.5 * (r.hi[0] - r.lo[0]) : r.r_out;
  return half < 0.5 * lateral_extent(e);
}

bool smooth_side_walls(const ensemble::Experiment& e) {
  if (!e.side_walls.empty()) return false;
  for (const auto& w : e.model.walls)
    if (w.kind == core::WallKind::plane && w.axis == 0 && w.mu == 0.0) return true;
  return false;
}

std::string drift_form_for(const ensemble::Experiment& e) {
  if (e.geometry == ensemble::Geometry::pile)
    return funnel_pile(e) ? "power" : "cubic";  // eq. 2.7a, 2.7b
  if (e.geometry == ensemble::Geometry::cylindrical_silo) return "exponential";
  if (e.geometry == ensemble::Geometry::silo) return smooth_side_walls(e) ? "linear" : "sinh";
  return "linear";
}

WallCondition wall_condition_for(const ensemble::Experiment& e,
                                 const ensemble::reducers::DriftFit& fit, double override_alpha) {
  WallCondition w;
  if (e.geometry == ensemble::Geometry::pile) {
    w.reason = "a pile: no side walls";
    return w;
  }
  if (std::isfinite(override_alpha)) {
    w.alpha = override_alpha;
    w.reason = "given (--wall-alpha)";
    return w;
  }
  const auto* c = outer_cylinder(e);
  const bool frictionless =
      e.geometry == ensemble::Geometry::cylindrical_silo ? c && c->mu == 0.0 : smooth_side_walls(e);
  if (frictionless) {
    w.alpha = -1;
    w.reason = "frictionless walls: no shear";
    return w;
  }
  // the drift at the wall as the closure will read it: its own expression of the fit
  const double R = lateral_extent(e);
  closure::Variables at_wall;
  at_wall.x = at_wall.R = at_wall.Rz = R;
  const double u_wall = closure::Expression(drift_expression(fit))(at_wall);
  char b[320];
  if (u_wall >= 0) {
    w.alpha = 0;
    std::snprintf(b, sizeof b, "frictional walls: the paper's alpha = 0 (u at the wall %.3g)",
                  u_wall);
  } else {
    w.alpha = -1;
    std::snprintf(
        b, sizeof b,
        "frictional walls, but the fitted drift at the wall points away from it (u = "
        "%.3g): alpha = 0 would have the wall pull the grains down; alpha = -1, no shear, "
        "the least it can carry",
        u_wall);
  }
  w.reason = b;
  return w;
}

}  // namespace forceline::pipeline
