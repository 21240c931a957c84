#pragma once
// The paper's fitted drift velocities (Krishnaraj & Nott 2024, eqs. 2.7-2.9), lengths in d_p,
// x from the silo's centre plane, r from the axis. R is the geometry's radius (the pile's
// R = 90), Rz the pile radius at depth z.
#include <string>
#include <vector>

namespace forceline::closure {

struct DriftPreset {
  std::string name;
  std::string equation;  // the paper's equation number and form, for outputs and docs
  double (*u)(double x, double z, double R, double Rz);
};

const std::vector<DriftPreset>& drift_presets();
// Throws std::invalid_argument listing the known names.
const DriftPreset& find_drift_preset(const std::string& name);

}  // namespace forceline::closure
