#include "ensemble/reducers/drift_fits.hpp"

#include <cmath>
#include <stdexcept>

namespace forceline::ensemble::reducers {

namespace {

struct Data {
  std::vector<double> x, u, w;  // x: c, or c / scale for the power law and the cubic
};
using Basis = std::vector<std::function<double(double)>>;

// Best linear coefficients p of u ~ sum_k p_k g_k(x) in the weighted least-squares sense,
// and the weighted residual. Householder QR of diag(sqrt w) G, not the normal equations, so
// exact data give the coefficients to round-off.
double linear_ls(const Data& d, const Basis& g, std::vector<double>& p) {
  const std::size_t n = d.x.size(), m = g.size();
  std::vector<double> A(n * m), y(n);
  for (std::size_t q = 0; q < n; ++q) {
    const double sw = std::sqrt(d.w[q]);
    for (std::size_t k = 0; k < m; ++k) A[q * m + k] = sw * g[k](d.x[q]);
    y[q] = sw * d.u[q];
  }
  p.assign(m, 0.0);
  if (n < m) return INFINITY;
  std::vector<double> v(n);
  for (std::size_t k = 0; k < m; ++k) {
    double norm = 0;
    for (std::size_t q = k; q < n; ++q) norm += A[q * m + k] * A[q * m + k];
    norm = std::sqrt(norm);
    if (norm == 0) return INFINITY;  // a basis function vanishing on every point
    const double alpha = A[k * m + k] > 0 ? -norm : norm;
    double vv = 0;
    for (std::size_t q = k; q < n; ++q) {
      v[q] = A[q * m + k] - (q == k ? alpha : 0.0);
      vv += v[q] * v[q];
    }
    auto reflect = [&](auto&& at) {  // x -= 2 v (v . x) / (v . v) on rows k..n-1
      double dot = 0;
      for (std::size_t q = k; q < n; ++q) dot += v[q] * at(q);
      const double s = 2 * dot / vv;
      for (std::size_t q = k; q < n; ++q) at(q) -= s * v[q];
    };
    for (std::size_t j = k; j < m; ++j)
      reflect([&](std::size_t q) -> double& { return A[q * m + j]; });
    reflect([&](std::size_t q) -> double& { return y[q]; });
  }
  for (std::size_t k = m; k-- > 0;) {
    double s = y[k];
    for (std::size_t j = k + 1; j < m; ++j) s -= A[k * m + j] * p[j];
    if (A[k * m + k] == 0) return INFINITY;
    p[k] = s / A[k * m + k];
  }
  double r = 0;
  for (std::size_t q = 0; q < n; ++q) {
    double f = 0;
    for (std::size_t k = 0; k < m; ++k) f += p[k] * g[k](d.x[q]);
    r += d.w[q] * (d.u[q] - f) * (d.u[q] - f);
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

const std::vector<std::string>& drift_forms() {
  static const std::vector<std::string> forms = {"linear", "sinh",        "power",
                                                 "cubic",  "exponential", "exponential_axis"};
  return forms;
}

const std::vector<std::string>& profile_forms(bool axisymmetric) {
  static const std::vector<std::string> axisym = {"power", "exponential", "exponential_axis",
                                                  "linear"};
  static const std::vector<std::string> cartesian = {"linear", "sinh", "power"};
  return axisymmetric ? axisym : cartesian;
}

std::string drift_forms_text() {
  std::string s;
  for (const auto& f : drift_forms()) s += (s.empty() ? "" : ", ") + f;
  return s;
}

DriftFit fit_drift(const std::string& form, const DriftPoints& points,
                   const std::function<double(double)>& scale_at) {
  const bool scaled = form == "power" || form == "cubic";
  Data d;
  double wsum = 0;
  for (std::size_t q = 0; q < points.c.size(); ++q) {
    const double w = q < points.weight.size() ? points.weight[q] : 1.0;
    if (!std::isfinite(points.u[q]) || !(w > 0)) continue;
    double x = points.c[q];
    if (scaled) {
      const double s = scale_at(q < points.z.size() ? points.z[q] : 0.0);
      if (!(s > 0)) continue;
      x /= s;
    }
    if (form == "power" && !(x > 0)) continue;
    d.x.push_back(x);
    d.u.push_back(points.u[q]);
    d.w.push_back(w);
    wsum += w;
  }
  DriftFit fit;
  fit.form = form;
  fit.points = static_cast<int>(d.x.size());
  if (d.x.size() < 3) throw std::runtime_error("drift fit '" + form + "': fewer than 3 points");
  std::vector<double> p;
  double res = 0;
  if (form == "linear") {
    res = linear_ls(d, {[](double x) { return x; }}, p);
    fit.params = p;
  } else if (form == "cubic") {  // eq. 2.7b, linear in its three coefficients
    if (d.x.size() < 4) throw std::runtime_error("drift fit 'cubic': fewer than 4 points");
    res = linear_ls(d,
                    {[](double s) { return s; }, [](double s) { return s * s; },
                     [](double s) { return s * s * s; }},
                    p);
    fit.params = p;
  } else if (form == "sinh" || form == "power" || form == "exponential" ||
             form == "exponential_axis") {
    std::function<Basis(double)> basis;
    double lo = 1e-4, hi = 1.0;
    if (form == "sinh") {
      basis = [](double b) { return Basis{[b](double x) { return std::sinh(b * x); }}; };
    } else if (form == "power") {
      lo = 0.01;
      hi = 3.0;
      basis = [](double b) { return Basis{[b](double x) { return std::pow(x, b); }}; };
    } else if (form == "exponential") {
      basis = [](double b) {
        return Basis{[](double) { return 1.0; }, [b](double x) { return std::exp(b * x); }};
      };
    } else {  // eq. 2.9 with its constant traded for a linear term: zero on the axis
      basis = [](double b) {
        return Basis{[](double x) { return x; }, [b](double x) { return std::expm1(b * x); }};
      };
    }
    const double b = golden(lo, hi, [&](double bb) { return linear_ls(d, basis(bb), p); });
    res = linear_ls(d, basis(b), p);
    fit.params = p;
    fit.params.push_back(b);
    fit.search_lo = lo;
    fit.search_hi = hi;
    // golden() stops within 1e-10 (1 + |a|) of a minimum: one at an end lies that close to it
    fit.at_search_bound = b - lo < 1e-8 * (1 + lo) || hi - b < 1e-8 * (1 + hi);
  } else {
    throw std::runtime_error("unknown drift form '" + form + "' (" + drift_forms_text() + ")");
  }
  fit.rms = std::sqrt(res / wsum);
  return fit;
}

DriftFit fit_drift(const std::string& form, const std::vector<double>& c,
                   const std::vector<double>& u, double scale) {
  DriftPoints pts;
  pts.c = c;
  pts.u = u;
  pts.u.resize(c.size(), NAN);
  pts.weight.assign(c.size(), 1.0);
  return fit_drift(form, pts, [scale](double) { return scale; });
}

}  // namespace forceline::ensemble::reducers
