#include "pipeline/closure_config.hpp"

#include "pipeline/drift_expression.hpp"
#include "pipeline/geometry.hpp"

namespace forceline::pipeline {

using nlohmann::json;

json closure_json(const ensemble::Experiment& e, const SurfaceResult& s,
                  const ensemble::reducers::DriftFit& fit, double D, double wall_alpha) {
  const double R = lateral_extent(e);
  json geo;
  if (e.geometry == "pile") {
    const SurfaceLine l = closure_surface(s, R, true);
    geo = {{"kind", "pile"},
           {"coordinates", e.planar ? "cartesian" : "axisymmetric"},
           {"surface", {{"x", l.x}, {"h", l.h}}}};
  } else if (e.geometry == "cylindrical_silo") {
    const SurfaceLine l = closure_surface(s, R, false);
    geo = {{"kind", "inward_silo"}, {"surface", {{"x", l.x}, {"h", l.h}}}, {"wall_alpha", wall_alpha}};
  } else {
    geo = {{"kind", "silo"},
           {"coordinates", "cartesian"},
           {"half_width", R},
           {"height", s.fill_height},
           {"wall_alpha", wall_alpha},
           {"symmetric", true}};
  }
  return {{"name", "closure"},
          {"description",
           "built by forceline pipeline from the ensemble of " + e.name +
               ": measured free surface, fitted drift (" + fit.form +
               "), measured D, rho g = mean weight of the grains / volume under the surface"},
          {"geometry", geo},
          {"drift", {{"expression", drift_expression(fit)}}},
          {"diffusivity", D},
          {"rho_g", s.rho_g},
          {"grid", {{"lateral_cells", 200}, {"depth_steps", 1000}}}};
}

}  // namespace forceline::pipeline
