#pragma once
// The closure the pipeline solves, built from the measurements as a typed configuration;
// DIR/closure/closure.json is its JSON (closure::to_json), which reruns it alone with
// `forceline closure` (docs/CLOSURE.md).
#include "closure/config.hpp"
#include "ensemble/experiment.hpp"
#include "ensemble/reducers/drift_fits.hpp"
#include "pipeline/surface_stage.hpp"

namespace forceline::pipeline {

// The measured free surface (piles, cylindrical silos) or fill height (silos), the fitted
// drift as an expression, the D and rho g the closure takes, and a silo's wall alpha (eq.
// 2.6), on the closure's default grid (closure::Problem).
closure::ClosureConfig closure_config(const ensemble::Experiment& e, const SurfaceResult& s,
                                      const ensemble::reducers::DriftFit& fit, double D,
                                      double wall_alpha);

}  // namespace forceline::pipeline
