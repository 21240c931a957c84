#pragma once
// A fitted drift (eqs. 2.7-2.9) as the closure's expression of x, R and Rz, every digit kept.
#include <string>

#include "ensemble/reducers/drift_fits.hpp"

namespace forceline::pipeline {

// Throws std::runtime_error for a form the closure has no expression for.
std::string drift_expression(const ensemble::reducers::DriftFit& f);

}  // namespace forceline::pipeline
