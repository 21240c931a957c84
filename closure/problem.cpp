#include "closure/problem.hpp"

#include <cmath>
#include <stdexcept>

namespace forceline::closure {

void Problem::validate() const {
  geometry.validate();
  auto bad = [](const std::string& s) { throw std::invalid_argument("closure problem: " + s); };
  if (lateral_cells < 3) bad("lateral_cells must be >= 3");
  if (depth_steps < 1) bad("depth_steps must be >= 1");
  if (!std::isfinite(rho_g) || rho_g < 0) bad("rho_g must be finite and >= 0");
  if (startup_steps < 0) bad("startup_steps must be >= 0");
  if (store_every < 1) bad("store_every must be >= 1");
  if (!(z_start >= 0) || !(z_start < geometry.depth)) bad("z_start must be in [0, depth)");
  if (initial && !(geometry.area(z_start) > 0))
    bad("an initial sigma_zz needs a region of non-zero width at z_start");
}

const char* to_string(DepthScheme s) {
  return s == DepthScheme::backward_euler ? "backward_euler" : "crank_nicolson";
}

}  // namespace forceline::closure
