#pragma once
// Least-squares fits of a drift profile u(c) to the paper's forms (eqs. 2.7-2.9): linear
// u = a c (smooth silo), sinh u = A sinh(b c) (bumpy silo), power law u = A (c/R)^b (funnel
// pile), cubic u = a s + b s^2 + c s^3 with s = r / R_z (rained pile, eq. 2.7b; R_z the
// pile's radius at the point's height), exponential u = A + B exp(b c) (peripheral silo),
// and exponential_axis u = a c + B (exp(b c) - 1), the peripheral form made to vanish on
// the axis as an axisymmetric drift must (the paper's eq. 2.9 has u(0) = -0.1).
// The nonlinear parameter b is found by a golden-section search on the residual, the linear
// ones by a Householder QR of the weighted design matrix.
#include <functional>
#include <string>
#include <vector>

namespace forceline::ensemble::reducers {

struct DriftFit {
  std::string form;            // "linear", "sinh", "power", "cubic", "exponential",
                               // "exponential_axis"
  std::vector<double> params;  // linear: a; sinh: A, b; power: A, b; cubic: a, b, c;
                               // exponential: A, B, b; exponential_axis: a, B, b
  double rms = 0;              // weighted root-mean-square residual over the points used
  int points = 0;
  // the nonlinear parameter b ended at an end of its search range (sinh, exponential[_axis]:
  // 1e-4..1; power: 0.01..3): the form does not describe these data, and its values beyond the
  // points are not to be trusted
  bool at_search_bound = false;
  double search_lo = 0, search_hi = 0;
};

// Points of a drift field: lateral coordinate, height, drift and weight (the bin's step count).
struct DriftPoints {
  std::vector<double> c, z, u, weight;
};

// The forms fit_drift knows, in the order above: "linear", "sinh", "power", "cubic",
// "exponential", "exponential_axis".
const std::vector<std::string>& drift_forms();
// The same as one line of text: "linear, sinh, ..., exponential_axis".
std::string drift_forms_text();
// The forms fitted to a depth-averaged profile u(c), by `forceline analyse` and the
// pipeline alike: axisymmetric power, exponential, exponential_axis, linear; Cartesian
// linear, sinh, power (the cubic of piles needs each bin's height, not the profile).
const std::vector<std::string>& profile_forms(bool axisymmetric);

// Minimises sum_q weight_q (u_q - form(c_q))^2 over the points with finite u and weight > 0.
// `scale_at(z)` is the length the lateral coordinate is divided by at height z for the
// power law (R, constant) and the cubic (R_z); points where it is not > 0 are skipped.
DriftFit fit_drift(const std::string& form, const DriftPoints& points,
                   const std::function<double(double)>& scale_at);

// An unweighted profile u(c) (NaN u skipped); `scale` is R for the power law and the cubic.
DriftFit fit_drift(const std::string& form, const std::vector<double>& c,
                   const std::vector<double>& u, double scale = 1.0);

}  // namespace forceline::ensemble::reducers
