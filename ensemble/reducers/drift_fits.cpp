#include "ensemble/reducers/drift_fits.hpp"

#include <cmath>
#include <functional>
#include <stdexcept>

namespace forceline::ensemble::reducers {

namespace {

struct Data {
  std::vector<double> c, u;
};

// Best linear coefficients of u ~ sum_k p_k g_k(c) (k <= 2) and the residual.
double linear_ls(const Data& d, const std::vector<std::function<double(double)>>& g,
                 std::vector<double>& p) {
  const std::size_t m = g.size();
  double A[2][2] = {{0, 0}, {0, 0}}, y[2] = {0, 0};
  for (std::size_t q = 0; q < d.c.size(); ++q) {
    double v[2];
    for (std::size_t k = 0; k < m; ++k) v[k] = g[k](d.c[q]);
    for (std::size_t k = 0; k < m; ++k) {
      y[k] += v[k] * d.u[q];
      for (std::size_t l = 0; l < m; ++l) A[k][l] += v[k] * v[l];
    }
  }
  p.assign(m, 0.0);
  if (m == 1) {
    p[0] = A[0][0] > 0 ? y[0] / A[0][0] : 0.0;
  } else {
    const double det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    if (det == 0) return INFINITY;
    p[0] = (y[0] * A[1][1] - y[1] * A[0][1]) / det;
    p[1] = (A[0][0] * y[1] - A[1][0] * y[0]) / det;
  }
  double r = 0;
  for (std::size_t q = 0; q < d.c.size(); ++q) {
    double f = 0;
    for (std::size_t k = 0; k < m; ++k) f += p[k] * g[k](d.c[q]);
    r += (d.u[q] - f) * (d.u[q] - f);
  }
  return r;
}

// Golden-section search for the nonlinear b in [lo, hi].
double golden(double lo, double hi, const std::function<double(double)>& f) {
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  double a = lo, b = hi, x1 = b - g * (b - a), x2 = a + g * (b - a);
  double f1 = f(x1), f2 = f(x2);
  for (int it = 0; it < 100 && b - a > 1e-10 * (1 + std::fabs(a)); ++it) {
    if (f1 < f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - g * (b - a);
      f1 = f(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + g * (b - a);
      f2 = f(x2);
    }
  }
  return 0.5 * (a + b);
}

}  // namespace

DriftFit fit_drift(const std::string& form, const std::vector<double>& c,
                   const std::vector<double>& u, double scale) {
  Data d;
  for (std::size_t q = 0; q < c.size() && q < u.size(); ++q)
    if (std::isfinite(u[q]) && (form != "power" || c[q] > 0)) {
      d.c.push_back(c[q]);
      d.u.push_back(u[q]);
    }
  DriftFit fit;
  fit.form = form;
  fit.points = static_cast<int>(d.c.size());
  if (d.c.size() < 3) throw std::runtime_error("drift fit '" + form + "': fewer than 3 points");
  std::vector<double> p;
  double res = 0;
  if (form == "linear") {
    res = linear_ls(d, {[](double x) { return x; }}, p);
    fit.params = p;
  } else if (form == "sinh" || form == "power" || form == "exponential") {
    std::function<std::vector<std::function<double(double)>>(double)> basis;
    double lo = 1e-4, hi = 1.0;
    if (form == "sinh") {
      basis = [](double b) {
        return std::vector<std::function<double(double)>>{
            [b](double x) { return std::sinh(b * x); }};
      };
    } else if (form == "power") {
      lo = 0.01;
      hi = 3.0;
      basis = [scale](double b) {
        return std::vector<std::function<double(double)>>{
            [b, scale](double x) { return std::pow(x / scale, b); }};
      };
    } else {
      basis = [](double b) {
        return std::vector<std::function<double(double)>>{
            [](double) { return 1.0; }, [b](double x) { return std::exp(b * x); }};
      };
    }
    const double b = golden(lo, hi, [&](double bb) { return linear_ls(d, basis(bb), p); });
    res = linear_ls(d, basis(b), p);
    fit.params = p;
    fit.params.push_back(b);
  } else {
    throw std::runtime_error("unknown drift form '" + form +
                             "' (linear, sinh, power, exponential)");
  }
  fit.rms = std::sqrt(res / static_cast<double>(d.c.size()));
  return fit;
}

}  // namespace forceline::ensemble::reducers
