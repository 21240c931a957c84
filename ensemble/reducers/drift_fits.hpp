#pragma once
// Least-squares fits of a drift profile u(c) to the paper's forms (eqs. 2.7-2.9): linear
// u = a c (smooth silo), sinh u = A sinh(b c) (bumpy silo), power law u = A (c/R)^b (funnel
// pile), exponential u = A + B exp(b c) (peripheral silo). The nonlinear parameter b is found
// by a golden-section search on the residual, the linear ones in closed form.
#include <string>
#include <vector>

namespace forceline::ensemble::reducers {

struct DriftFit {
  std::string form;            // "linear", "sinh", "power", "exponential"
  std::vector<double> params;  // linear: a; sinh: A, b; power: A, b; exponential: A, B, b
  double rms = 0;              // root-mean-square residual over the points used
  int points = 0;
};

// Points with NaN u are skipped; `scale` is R for the power law.
DriftFit fit_drift(const std::string& form, const std::vector<double>& c,
                   const std::vector<double>& u, double scale = 1.0);

}  // namespace forceline::ensemble::reducers
