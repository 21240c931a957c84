#include "closure/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace forceline::closure {

const char* to_string(GeometryKind k) {
  switch (k) {
    case GeometryKind::channel:
      return "channel";
    case GeometryKind::silo:
      return "silo";
    case GeometryKind::periodic:
      return "periodic";
    case GeometryKind::cone_pile:
      return "cone_pile";
    case GeometryKind::surface_pile:
      return "surface_pile";
    case GeometryKind::inward_sloping_silo:
      return "inward_sloping_silo";
    case GeometryKind::surface_inward_silo:
      return "surface_inward_silo";
  }
  return "?";
}

namespace {

void check_surface(const std::vector<double>& x, const std::vector<double>& h, bool decreasing) {
  if (x.size() != h.size() || x.size() < 2)
    throw std::invalid_argument("surface: x and h must have the same length >= 2");
  if (x.front() != 0.0) throw std::invalid_argument("surface: x must start at 0 (the axis)");
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(h[i]))
      throw std::invalid_argument("surface: values must be finite");
    if (h[i] < 0) throw std::invalid_argument("surface: heights must be >= 0 above the base");
    if (i == 0) continue;
    if (!(x[i] > x[i - 1])) throw std::invalid_argument("surface: x must be strictly increasing");
    if (decreasing ? !(h[i] < h[i - 1]) : !(h[i] > h[i - 1]))
      throw std::invalid_argument(decreasing ? "surface: a pile's h must be strictly decreasing"
                                             : "surface: h must be strictly increasing");
  }
}

}  // namespace

Geometry Geometry::channel(Coordinates c, double x_min, double x_max, double H, Boundary l,
                           Boundary r) {
  Geometry g;
  g.kind = GeometryKind::channel;
  g.coordinates = c;
  g.depth = H;
  g.radius = std::max(std::fabs(x_min), std::fabs(x_max));
  g.left = PiecewiseLinear::constant(x_min);
  g.right = PiecewiseLinear::constant(x_max);
  g.left_boundary = l;
  g.right_boundary = r;
  g.validate();
  return g;
}

Geometry Geometry::silo(Coordinates c, double R, double H, double alpha, bool symmetric) {
  if (c == Coordinates::axisymmetric && !symmetric)
    throw std::invalid_argument("silo: an axisymmetric silo is always symmetric");
  const Boundary wall{BoundaryKind::wall, alpha};
  Geometry g =
      symmetric ? channel(c, 0.0, R, H, Boundary{}, wall) : channel(c, -R, R, H, wall, wall);
  g.kind = GeometryKind::silo;
  g.radius = R;
  return g;
}

Geometry Geometry::periodic(double x_min, double x_max, double H) {
  const Boundary p{BoundaryKind::periodic, 0.0};
  Geometry g = channel(Coordinates::cartesian, x_min, x_max, H, p, p);
  g.kind = GeometryKind::periodic;
  return g;
}

Geometry Geometry::cone_pile(Coordinates c, double R, double angle_deg) {
  if (!(angle_deg > 0 && angle_deg < 90) || !(R > 0))
    throw std::invalid_argument("pile: need R > 0 and 0 < angle < 90 degrees");
  Geometry g;
  g.kind = GeometryKind::cone_pile;
  g.coordinates = c;
  g.radius = R;
  g.angle_deg = angle_deg;
  g.depth = R * std::tan(angle_deg * std::numbers::pi / 180.0);
  g.right = PiecewiseLinear{{0.0, g.depth}, {0.0, R}};
  g.validate();
  return g;
}

Geometry Geometry::surface_pile(Coordinates c, const std::vector<double>& x,
                                const std::vector<double>& h) {
  check_surface(x, h, true);
  Geometry g;
  g.kind = GeometryKind::surface_pile;
  g.coordinates = c;
  g.surface_x = x;
  g.surface_h = h;
  g.radius = x.back();
  g.depth = h.front();
  // Depth below the top of the point at x[i] is h[0] - h[i]: R_z is the inverse table.
  PiecewiseLinear right;
  for (std::size_t i = 0; i < x.size(); ++i) {
    right.z.push_back(h.front() - h[i]);
    right.v.push_back(x[i]);
  }
  if (right.z.back() < g.depth) {  // the edge at x.back() stands h.back() above the base
    right.z.push_back(g.depth);
    right.v.push_back(x.back());
  }
  g.right = right;
  g.validate();
  return g;
}

Geometry Geometry::inward_sloping_silo(double R, double H, double angle_deg, double alpha) {
  if (!(angle_deg > 0 && angle_deg < 90) || !(R > 0) || !(H > 0))
    throw std::invalid_argument("inward sloping silo: need R, H > 0 and 0 < angle < 90 degrees");
  const double z_axis = R * std::tan(angle_deg * std::numbers::pi / 180.0);
  if (!(z_axis < H))
    throw std::invalid_argument("inward sloping silo: the free surface reaches below the base");
  Geometry g;
  g.kind = GeometryKind::inward_sloping_silo;
  g.coordinates = Coordinates::axisymmetric;
  g.angle_deg = angle_deg;
  g.radius = R;
  g.depth = H;
  g.left = PiecewiseLinear{{0.0, z_axis, H}, {R, 0.0, 0.0}};
  g.right = PiecewiseLinear::constant(R);
  g.right_boundary = Boundary{BoundaryKind::wall, alpha};
  g.validate();
  return g;
}

Geometry Geometry::surface_inward_silo(const std::vector<double>& x, const std::vector<double>& h,
                                       double alpha) {
  check_surface(x, h, false);
  Geometry g;
  g.kind = GeometryKind::surface_inward_silo;
  g.coordinates = Coordinates::axisymmetric;
  g.surface_x = x;
  g.surface_h = h;
  g.radius = x.back();
  g.depth = h.back();
  PiecewiseLinear left;
  for (std::size_t i = x.size(); i-- > 0;) {
    left.z.push_back(h.back() - h[i]);
    left.v.push_back(x[i]);
  }
  if (left.z.back() < g.depth) {
    left.z.push_back(g.depth);
    left.v.push_back(0.0);
  }
  g.left = left;
  g.right = PiecewiseLinear::constant(x.back());
  g.right_boundary = Boundary{BoundaryKind::wall, alpha};
  g.validate();
  return g;
}

void Geometry::validate() const {
  auto bad = [](const std::string& s) { throw std::invalid_argument("geometry: " + s); };
  if (!(depth > 0) || !std::isfinite(depth)) bad("depth must be > 0");
  for (const PiecewiseLinear* b : {&left, &right}) {
    if (b->z.empty() || b->z.size() != b->v.size()) bad("bad bound table");
    for (std::size_t i = 1; i < b->z.size(); ++i)
      if (!(b->z[i] > b->z[i - 1])) bad("bound depths must increase");
  }
  for (double z : breakpoints()) {
    if (left(z) > right(z)) bad("left bound beyond the right bound");
    if (z > 0 && !(right(z) > left(z))) bad("empty region below the top");
  }
  if (coordinates == Coordinates::axisymmetric && left(depth) < 0) bad("negative radius");
  auto check_end = [&](const Boundary& b, const PiecewiseLinear& pos) {
    if (b.kind == BoundaryKind::wall || b.kind == BoundaryKind::periodic) {
      if (!pos.is_constant()) bad("a wall or periodic end must not move with depth");
    }
    if (b.kind == BoundaryKind::wall && !std::isfinite(b.alpha)) bad("alpha must be finite");
  };
  check_end(left_boundary, left);
  check_end(right_boundary, right);
  if ((left_boundary.kind == BoundaryKind::periodic) !=
      (right_boundary.kind == BoundaryKind::periodic))
    bad("periodic must apply to both ends");
  if (left_boundary.kind == BoundaryKind::periodic && coordinates == Coordinates::axisymmetric)
    bad("periodic ends need Cartesian coordinates");
  if (coordinates == Coordinates::axisymmetric && left_boundary.kind == BoundaryKind::wall &&
      left(0) == 0.0)
    bad("a wall on the axis");
}

std::vector<double> Geometry::breakpoints() const {
  std::vector<double> z{0.0, depth};
  for (const PiecewiseLinear* b : {&left, &right})
    for (double d : b->z)
      if (d > 0 && d < depth) z.push_back(d);
  std::sort(z.begin(), z.end());
  z.erase(std::unique(z.begin(), z.end()), z.end());
  return z;
}

double Geometry::measure(double x0, double x1) const {
  return coordinates == Coordinates::cartesian ? x1 - x0 : 0.5 * (x1 - x0) * (x1 + x0);
}

double Geometry::volume(double z0, double z1) const {
  double v = 0;
  const std::vector<double> bp = breakpoints();
  double lo = z0;
  for (std::size_t k = 0; k <= bp.size(); ++k) {
    const double hi = k < bp.size() ? std::min(bp[k], z1) : z1;
    if (hi > lo) {
      // area(z) is quadratic on a piece where both bounds are linear: Simpson is exact.
      v += (hi - lo) / 6.0 * (area(lo) + 4.0 * area(0.5 * (lo + hi)) + area(hi));
      lo = hi;
    }
  }
  return v;
}

double Geometry::azimuthal_factor() const {
  return coordinates == Coordinates::axisymmetric ? 2.0 * std::numbers::pi : 1.0;
}

}  // namespace forceline::closure
