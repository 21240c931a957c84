#pragma once
// The closure's configuration built from the measurements, as the JSON of `forceline
// closure` (docs/CLOSURE.md): DIR/closure/closure.json, which reruns the closure alone.
#include <nlohmann/json.hpp>

#include "ensemble/experiment.hpp"
#include "ensemble/reducers/drift_fits.hpp"
#include "pipeline/surface_stage.hpp"

namespace forceline::pipeline {

// The measured free surface (piles, cylindrical silos) or fill height (silos), the fitted
// drift as an expression, the D and rho g the closure takes, and a silo's wall alpha.
nlohmann::json closure_json(const ensemble::Experiment& e, const SurfaceResult& s,
                            const ensemble::reducers::DriftFit& fit, double D, double wall_alpha);

}  // namespace forceline::pipeline
