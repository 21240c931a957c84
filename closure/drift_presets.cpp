#include "closure/drift_presets.hpp"

#include <cmath>
#include <stdexcept>

namespace forceline::closure {

namespace {

// eq. 2.7a: funnel-deposited pile, independent of z.
double funnel_pile(double r, double, double R, double) {
  return r > 0 ? 0.28 * std::pow(r / R, 0.29) : 0.0;
}
// eq. 2.7b: rained pile, self-similar in s = r / R_z.
double rained_pile(double r, double, double, double Rz) {
  const double s = Rz > 0 ? r / Rz : 0.0;
  return 0.32 * s + 0.3 * s * s - 0.44 * s * s * s;
}
// eq. 2.8a: rectangular silo with bumpy frictional walls.
double bumpy_silo(double x, double, double, double) {
  return 0.17 * std::sinh(0.135 * x);
}
// eq. 2.8b: rectangular silo with smooth frictionless walls.
double smooth_silo(double x, double, double, double) {
  return 1.3e-3 * x;
}
// eq. 2.9: cylindrical silo filled by peripheral deposition (inward drift near the axis).
double peripheral_silo(double r, double, double, double) {
  return -0.1 + 6.6e-4 * std::exp(0.148 * r);
}

}  // namespace

const std::vector<DriftPreset>& drift_presets() {
  static const std::vector<DriftPreset> presets = {
      {"funnel_pile", "eq. 2.7a: u_r = 0.28 (r/R)^0.29", funnel_pile},
      {"rained_pile", "eq. 2.7b: u_r = 0.32 s + 0.3 s^2 - 0.44 s^3, s = r/R_z", rained_pile},
      {"bumpy_silo", "eq. 2.8a: u_x = 0.17 sinh(0.135 x)", bumpy_silo},
      {"smooth_silo", "eq. 2.8b: u_x = 1.3e-3 x", smooth_silo},
      {"peripheral_silo", "eq. 2.9: u_r = -0.1 + 6.6e-4 exp(0.148 r)", peripheral_silo},
  };
  return presets;
}

const DriftPreset& find_drift_preset(const std::string& name) {
  std::string known;
  for (const auto& p : drift_presets()) {
    if (p.name == name) return p;
    known += (known.empty() ? "" : ", ") + p.name;
  }
  throw std::invalid_argument("unknown drift preset '" + name + "' (known: " + known + ")");
}

}  // namespace forceline::closure
