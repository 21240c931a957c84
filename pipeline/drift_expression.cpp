#include "pipeline/drift_expression.hpp"

#include <stdexcept>

#include "pipeline/text.hpp"

namespace forceline::pipeline {

std::string drift_expression(const ensemble::reducers::DriftFit& f) {
  const auto& p = f.params;
  if (f.form == "linear") return num(p[0]) + "*x";
  if (f.form == "sinh") return num(p[0]) + "*sinh(" + num(p[1]) + "*x)";
  if (f.form == "power") return num(p[0]) + "*(x/R)^" + num(p[1]);
  if (f.form == "exponential") return num(p[0]) + "+" + num(p[1]) + "*exp(" + num(p[2]) + "*x)";
  if (f.form == "exponential_axis")
    return num(p[0]) + "*x+" + num(p[1]) + "*(exp(" + num(p[2]) + "*x)-1)";
  if (f.form == "cubic") {  // s = x / Rz, Rz the closure's lateral extent at the depth (0 at
                            // the apex, where x = 0 too: the 1e-300 makes s = 0 there)
    const std::string s = "(x/(Rz+1e-300))";
    return num(p[0]) + "*" + s + "+" + num(p[1]) + "*" + s + "^2+" + num(p[2]) + "*" + s + "^3";
  }
  throw std::runtime_error("no closure expression for the drift form '" + f.form + "'");
}

}  // namespace forceline::pipeline
