#pragma once
// Synthetic inputs of the pipeline's stages: the tiny examples' experiments and analyses
// whose drift and diffusivity are known.
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "ensemble/experiment.hpp"
#include "ensemble/reducers/analysis_file.hpp"

namespace forceline::test {

inline ensemble::Experiment example(const std::string& name) {
  return ensemble::read_experiment(std::string(FORCELINE_SOURCE_DIR) + "/examples/" + name +
                                   ".json");
}

// A Cartesian analysis over -R..R in bins of `bin` with u = u(c) (odd in c), D_x, D_y.
inline ensemble::reducers::AnalysisFile synthetic_analysis(double R, double bin,
                                                           const std::function<double(double)>& u,
                                                           double D_x, double D_y) {
  ensemble::reducers::AnalysisFile a;
  const int n = static_cast<int>(std::lround(2 * R / bin));
  for (int i = 0; i < n; ++i) {
    const double c = -R + (i + 0.5) * bin;
    a.u_profile_coordinate.push_back(c);
    a.u_profile.push_back(u(c));
  }
  a.D_x = D_x;
  a.D_y = D_y;
  return a;
}

}  // namespace forceline::test
