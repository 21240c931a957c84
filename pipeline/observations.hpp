#pragma once
// Measured profiles for the closure's comparison: the reducers read HDF5 (they own the
// layout, ensemble/reducers/analysis_file.hpp), the closure reads CSV; here both become
// closure::Observation, so that closure never includes ensemble.
#include <string>
#include <utility>
#include <vector>

#include "closure/comparison.hpp"
#include "ensemble/reducers/analysis_file.hpp"

namespace forceline::pipeline {

std::vector<closure::Observation> observations(
    const std::vector<ensemble::reducers::NamedProfile>& profiles);

// By extension: .csv the closure's reader, else HDF5 with the comparison groups at the root
// (docs/CLOSURE.md). Throws std::runtime_error naming the file and what is wrong.
std::vector<closure::Observation> read_observations(const std::string& path);

// sqrt(mean((a - b)^2)) over the points where both are finite, and the rms of b there
// (NaN, NaN where there is none).
std::pair<double, double> l2_between(const closure::Observation& a, const closure::Observation& b);

}  // namespace forceline::pipeline
