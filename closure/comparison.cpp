#include "closure/comparison.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

namespace forceline::closure {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

bool known(const std::string& q) {
  const auto& k = comparison_quantities();
  return std::find(k.begin(), k.end(), q) != k.end();
}

double parse_number(const std::string& s, const std::string& where) {
  if (s.empty()) return nan;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0')
    throw std::runtime_error(where + ": '" + s + "' is not a number");
  return v;
}

std::vector<Observation> read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + ": empty");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != "quantity,coordinate,value,stderr" && line != "quantity,coordinate,value")
    throw std::runtime_error(path +
                             ": line 1: expected the header quantity,coordinate,value,stderr");
  std::map<std::string, Observation> by;
  std::vector<std::string> order;
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cols;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cols.push_back(c);
    if (line.back() == ',') cols.emplace_back();
    const std::string where = path + ": line " + std::to_string(n);
    if (cols.size() < 3 || cols.size() > 4)
      throw std::runtime_error(where + ": expected 3 or 4 columns");
    if (!known(cols[0])) throw std::runtime_error(where + ": unknown quantity '" + cols[0] + "'");
    auto it = by.find(cols[0]);
    if (it == by.end()) {
      order.push_back(cols[0]);
      it = by.emplace(cols[0], Observation{cols[0], {}, {}, {}}).first;
    }
    const double x = parse_number(cols[1], where), v = parse_number(cols[2], where);
    if (!std::isfinite(x) || !std::isfinite(v))
      throw std::runtime_error(where + ": coordinate and value must be finite");
    it->second.coordinate.push_back(x);
    it->second.value.push_back(v);
    it->second.standard_error.push_back(cols.size() == 4 ? parse_number(cols[3], where) : nan);
  }
  std::vector<Observation> out;
  for (const auto& q : order) out.push_back(by[q]);
  return out;
}

// Linear interpolation of y(x) at t (x increasing); NaN outside [lo, hi]; constant beyond
// the first/last node inside [lo, hi].
double interpolate(const std::vector<double>& x, const std::vector<double>& y, double t, double lo,
                   double hi) {
  if (t < lo || t > hi || x.empty()) return nan;
  if (t <= x.front()) return y.front();
  if (t >= x.back()) return y.back();
  const std::size_t i =
      static_cast<std::size_t>(std::upper_bound(x.begin(), x.end(), t) - x.begin()) - 1;
  const double w = (t - x[i]) / (x[i + 1] - x[i]);
  return (1 - w) * y[i] + w * y[i + 1];
}

}  // namespace

const std::vector<std::string>& comparison_quantities() {
  static const std::vector<std::string> q = {"base_sigma_zz", "base_sigma_xz", "wall_shear",
                                             "wall_shear_left", "mean_sigma_zz"};
  return q;
}

std::vector<Observation> read_observations(const std::string& path) {
  return read_csv(path);
}

std::vector<ComparisonRow> compare(const Solution& s, double depth,
                                   const std::vector<Observation>& observations) {
  const Eigen::Index last = s.levels() - 1, n = s.sigma_zz.cols();
  std::vector<double> bx(n), bzz(n), bxz(n);
  const Eigen::VectorXd xz = s.sigma_xz_centres(last);
  for (Eigen::Index j = 0; j < n; ++j) {
    bx[j] = s.x_centres(last, j);
    bzz[j] = s.sigma_zz(last, j);
    bxz[j] = xz[j];
  }
  const double x_lo = s.x_faces(last, 0), x_hi = s.x_faces(last, n);
  std::vector<double> wl(s.z.size()), wr(s.z.size()), mean(s.z.size());
  for (std::size_t l = 0; l < s.z.size(); ++l) {
    wl[l] = s.wall_shear_left[l];
    wr[l] = s.wall_shear_right[l];
    mean[l] = s.mean_sigma_zz[l];
  }
  std::vector<ComparisonRow> rows;
  for (const Observation& o : observations) {
    ComparisonRow r;
    r.quantity = o.quantity;
    double sum2 = 0, sumo2 = 0, chi2 = 0;
    std::size_t nchi = 0;
    for (std::size_t i = 0; i < o.value.size(); ++i) {
      double model = nan;
      const double c = o.coordinate[i];
      if (o.quantity == "base_sigma_zz")
        model = interpolate(bx, bzz, c, x_lo, x_hi);
      else if (o.quantity == "base_sigma_xz")
        model = interpolate(bx, bxz, c, x_lo, x_hi);
      else if (o.quantity == "wall_shear")
        model = interpolate(s.z, wr, depth - c, 0, depth);
      else if (o.quantity == "wall_shear_left")
        model = interpolate(s.z, wl, depth - c, 0, depth);
      else if (o.quantity == "mean_sigma_zz")
        model = interpolate(s.z, mean, depth - c, 0, depth);
      if (!std::isfinite(model)) {
        ++r.skipped;
        continue;
      }
      const double d = model - o.value[i];
      ++r.points;
      sum2 += d * d;
      sumo2 += o.value[i] * o.value[i];
      r.max_abs = std::max(r.max_abs, std::fabs(d));
      const double se = o.standard_error.empty() ? nan : o.standard_error[i];
      if (se > 0) {
        chi2 += (d / se) * (d / se);
        ++nchi;
      }
    }
    if (r.points > 0) {
      r.l2 = std::sqrt(sum2 / r.points);
      r.rms_measured = std::sqrt(sumo2 / r.points);
    }
    r.chi2_points = nchi;
    r.chi2_per_point = nchi > 0 ? chi2 / nchi : nan;
    rows.push_back(r);
  }
  return rows;
}

std::string comparison_csv(const std::vector<ComparisonRow>& rows) {
  std::ostringstream s;
  s << "quantity,points,skipped,l2,max_abs,rms_measured,chi2_per_point,chi2_points\n";
  char b[256];
  for (const auto& r : rows) {
    std::snprintf(b, sizeof b, "%s,%zu,%zu,%.10g,%.10g,%.10g,%.10g,%zu\n", r.quantity.c_str(),
                  r.points, r.skipped, r.l2, r.max_abs, r.rms_measured, r.chi2_per_point,
                  r.chi2_points);
    s << b;
  }
  return s.str();
}

}  // namespace forceline::closure
